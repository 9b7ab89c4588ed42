#pragma once
// Internal: the driver owns the scanner state and feeds the parser (bison's
// calc++ pattern). Only lexer.ll, parser.yy and frontend.cpp include this.

#include <deque>
#include <memory>
#include <string>

#include "parser.hpp"
#include "wpca/wplang/frontend.hpp"

namespace wpca::lang {

class Driver {
 public:
  enum class Mode { Program, Expression, Tokens };

  Driver();
  ~Driver();
  // Starts on a new input; the scanner state and the parser are reused (a
  // bison parser allocates its whole stack when constructed).
  void reset(const SourceFile& file, DiagnosticSink& sink, Mode mode);
  Driver(const Driver&) = delete;
  Driver& operator=(const Driver&) = delete;

  // Called by the parser; first returns the token that selects the start rule.
  Parser::symbol_type next_token();
  // One token straight from the scanner (used by next_token and tokenize).
  Parser::symbol_type scan();

  bool run_parser();

  // Parser callbacks.
  void add(Decl decl) { program.decls.push_back(std::move(decl)); }
  void error(const SourceRange& range, const std::string& message) { sink_->error(range, message); }
  void warning(const SourceRange& range, const std::string& message) { sink_->warning(range, message); }

  // Scanner callbacks.
  SourceRange& location() { return location_; }
  void advance(const char* text, std::size_t length);
  // "[RxZ2]": a bracketed product written without spaces; split into tokens.
  Parser::symbol_type split_product_word(const std::string& word);
  [[nodiscard]] bool after_open_bracket() const { return last_kind_ == Parser::symbol_kind::S_LBRACKET; }

  Program program;
  ExprUnit unit;
  const std::string* file_name() const { return &file_->name; }
  const std::string& last_text() const { return last_text_; }

 private:
  const SourceFile* file_ = nullptr;
  DiagnosticSink* sink_ = nullptr;
  Mode mode_ = Mode::Program;
  std::unique_ptr<Parser> parser_;
  bool start_sent_ = false;
  void* scanner_ = nullptr;  // yyscan_t
  void* buffer_ = nullptr;   // YY_BUFFER_STATE
  SourceRange location_;
  std::string last_text_;
  std::deque<Parser::symbol_type> pending_;
  Parser::symbol_kind_type last_kind_ = Parser::symbol_kind::S_YYEMPTY;
  static constexpr int kMaxNesting = 256;
  int depth_ = 0;
};

}  // namespace wpca::lang
