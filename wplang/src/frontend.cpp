// The driver (bison calc++ pattern) and the public front-end entry points.
#include <fmt/format.h>

#include "driver.hpp"

namespace wpca::lang {

void Driver::advance(const char* text, std::size_t length) {
  if (mode_ == Mode::Tokens) last_text_.assign(text, length);
  // Columns count code points: skip UTF-8 continuation bytes (10xxxxxx).
  for (std::size_t i = 0; i < length; ++i) {
    const auto c = static_cast<unsigned char>(text[i]);
    if (c == '\n')
      location_.lines(1);
    else if ((c & 0xC0) != 0x80)
      location_.columns(1);
  }
}

Parser::symbol_type Driver::next_token() {
  if (!start_sent_) {
    start_sent_ = true;
    SourceRange at = location_;
    return mode_ == Mode::Expression ? Parser::make_START_EXPRESSION(at) : Parser::make_START_PROGRAM(at);
  }
  Parser::symbol_type token = [&] {
    if (!pending_.empty()) {
      Parser::symbol_type t = std::move(pending_.front());
      pending_.pop_front();
      return t;
    }
    return scan();
  }();
  last_kind_ = token.kind();
  // Bound the nesting so recursive passes cannot exhaust the stack.
  using K = Parser::symbol_kind;
  const auto kind = token.kind();
  if (kind == K::S_LPAREN || kind == K::S_LBRACKET || kind == K::S_LBRACE) {
    if (++depth_ > kMaxNesting) {
      error(token.location, fmt::format("brackets nested more than {} deep", kMaxNesting));
      return Parser::make_END(token.location);
    }
  } else if (kind == K::S_RPAREN || kind == K::S_RBRACKET || kind == K::S_RBRACE) {
    depth_ = depth_ > 0 ? depth_ - 1 : 0;
  }
  return token;
}

Parser::symbol_type Driver::split_product_word(const std::string& word) {
  // The scanner has already advanced over the whole word; rebuild each part's range.
  SourceRange at = location_;
  at.end = at.begin;
  auto part = [&](std::size_t length) {
    at.begin = at.end;
    at.end.column += static_cast<int>(length);
    return at;
  };
  std::size_t i = 0;
  while (i < word.size()) {
    if (word[i] == 'x') {
      pending_.push_back(Parser::make_TIMES(part(1)));
      ++i;
    } else if (word.compare(i, 2, "R2") == 0) {
      pending_.push_back(Parser::make_GROUP_R2(part(2)));
      i += 2;
    } else if (word.compare(i, 2, "O2") == 0) {
      pending_.push_back(Parser::make_GROUP_O(part(2)));
      i += 2;
    } else if (word[i] == 'Z') {
      std::size_t j = i + 1;
      while (j < word.size() && word[j] >= '0' && word[j] <= '9') ++j;
      pending_.push_back(Parser::make_GROUP_Z(word.substr(i + 1, j - i - 1), part(j - i)));
      i = j;
    } else {
      const char c = word[i];
      const SourceRange r = part(1);
      pending_.push_back(c == 'R'   ? Parser::make_GROUP_R(r)
                         : c == 'e' ? Parser::make_GROUP_E(r)
                         : c == 'O' ? Parser::make_GROUP_O(r)
                                    : Parser::make_GROUP_T(r));
      ++i;
    }
  }
  Parser::symbol_type first = std::move(pending_.front());
  pending_.pop_front();
  return first;
}

bool Driver::run_parser() {
  if (!parser_) parser_ = std::make_unique<Parser>(*this);
  return parser_->parse() == 0;
}

namespace {
// One driver (scanner + parser) per thread, reset for every input.
Driver& driver_for(const SourceFile& file, DiagnosticSink& sink, Driver::Mode mode) {
  thread_local Driver driver;
  driver.reset(file, sink, mode);
  return driver;
}
}  // namespace

std::optional<Program> parse_program(const SourceFile& file, DiagnosticSink& sink) {
  Driver& driver = driver_for(file, sink, Driver::Mode::Program);
  const bool ok = driver.run_parser();
  if (!ok && driver.program.decls.empty() && sink.has_errors()) return std::nullopt;
  return std::move(driver.program);
}

std::optional<ExprUnit> parse_expression(const SourceFile& file, DiagnosticSink& sink) {
  Driver& driver = driver_for(file, sink, Driver::Mode::Expression);
  if (!driver.run_parser()) return std::nullopt;
  return std::move(driver.unit);
}

std::vector<Token> tokenize(const SourceFile& file, DiagnosticSink& sink) {
  Driver& driver = driver_for(file, sink, Driver::Mode::Tokens);
  std::vector<Token> tokens;
  for (;;) {
    Parser::symbol_type t = driver.next_token();
    if (t.kind() == Parser::symbol_kind::S_START_PROGRAM) continue;
    Token token;
    token.kind = Parser::symbol_name(t.kind());
    token.text = t.kind() == Parser::symbol_kind::S_YYEOF ? std::string() : driver.last_text();
    token.range = t.location;
    tokens.push_back(std::move(token));
    if (t.kind() == Parser::symbol_kind::S_YYEOF) break;
  }
  return tokens;
}

}  // namespace wpca::lang
