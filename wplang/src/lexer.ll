/* The WP scanner (docs/language.md §1): a reentrant flex scanner compiled as
   C++. Multi-byte symbols are matched as string literals (a character class
   would match single bytes); stray and invalid bytes are caught by byte-range
   patterns and reported with their location. */
%option reentrant noyywrap nounput noinput nodefault batch 8bit never-interactive
%option warn
%option extra-type="wpca::lang::Driver*"

%{
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <string>

#include <fmt/format.h>

#include "driver.hpp"

using wpca::lang::Parser;

#define YY_DECL Parser::symbol_type wpca_scan(yyscan_t yyscanner)
YY_DECL;
#define YY_USER_ACTION yyextra->advance(yytext, static_cast<std::size_t>(yyleng));
#define LOC (yyextra->location())

namespace {
// The string between the quotes with its escapes resolved; reports unknown
// escapes and bytes that are not UTF-8.
std::string unescape(const char* text, std::size_t length, wpca::lang::Driver& driver) {
  std::string out;
  bool bad_escape = false;
  for (std::size_t i = 1; i + 1 < length; ++i) {
    char c = text[i];
    if (c == '\\' && i + 2 < length) {
      char n = text[++i];
      if (n == 'n') out += '\n';
      else if (n == 't') out += '\t';
      else if (n == '"' || n == '\\') out += n;
      else { out += n; bad_escape = true; }
    } else {
      out += c;
    }
  }
  if (bad_escape) driver.error(driver.location(), "unknown escape in string (use \\\" \\\\ \\n or \\t)");
  for (std::size_t i = 0; i < out.size();) {
    const auto b = static_cast<unsigned char>(out[i]);
    std::size_t n = b < 0x80 ? 1 : (b >= 0xC2 && b <= 0xDF) ? 2 : (b >= 0xE0 && b <= 0xEF) ? 3 : (b >= 0xF0 && b <= 0xF4) ? 4 : 0;
    bool ok = n > 0 && i + n <= out.size();
    for (std::size_t k = 1; ok && k < n; ++k) ok = (static_cast<unsigned char>(out[i + k]) & 0xC0) == 0x80;
    if (!ok || (b < 0x20 && b != '\t' && b != '\n')) {
      driver.error(driver.location(), ok ? "control character in string" : "invalid UTF-8 in string");
      break;
    }
    i += n;
  }
  return out;
}

// Digits after Z, Z_ or as Unicode subscripts (U+2080..U+2089: E2 82 80..89).
std::string cyclic_digits(const char* text) {
  std::string s(text + 1);
  if (!s.empty() && s[0] == '_') return s.substr(1);
  if (!s.empty() && s[0] >= '0' && s[0] <= '9') return s;
  std::string digits;
  for (std::size_t i = 2; i < s.size(); i += 3)
    digits += static_cast<char>('0' + (static_cast<unsigned char>(s[i]) - 0x80));
  return digits;
}

std::uint32_t decode_utf8(const char* t, int length) {
  auto b = [&](int i) { return static_cast<std::uint32_t>(static_cast<unsigned char>(t[i])); };
  if (length == 2) return ((b(0) & 0x1F) << 6) | (b(1) & 0x3F);
  if (length == 3) return ((b(0) & 0x0F) << 12) | ((b(1) & 0x3F) << 6) | (b(2) & 0x3F);
  return ((b(0) & 0x07) << 18) | ((b(1) & 0x3F) << 12) | ((b(2) & 0x3F) << 6) | (b(3) & 0x3F);
}
}  // namespace
%}

DIGIT     [0-9]
IDSTART   [A-Za-z_]
IDCHAR    [A-Za-z0-9_]
GROUPW    (R2|R|e|O2|O|T|Z{DIGIT}+)
SUB       \xE2\x82[\x80-\x89]
U2        [\xC2-\xDF][\x80-\xBF]
U3        \xE0[\xA0-\xBF][\x80-\xBF]|[\xE1-\xEC\xEE\xEF][\x80-\xBF][\x80-\xBF]|\xED[\x80-\x9F][\x80-\xBF]
U4        \xF0[\x90-\xBF][\x80-\xBF][\x80-\xBF]|[\xF1-\xF3][\x80-\xBF][\x80-\xBF][\x80-\xBF]|\xF4[\x80-\x8F][\x80-\xBF][\x80-\xBF]

%%

%{
  LOC.step();
%}

[ \t\r]+                { LOC.step(); }
\n+                     { LOC.step(); }
"#"[^\n]*               { LOC.step(); }
"//"[^\n]*              { LOC.step(); }

"≀"|"wr"|"\\"           { return Parser::make_WREATH(LOC); }
"×"                     { return Parser::make_TIMES(LOC); }
"⟂"|"perp"              { return Parser::make_PERP(LOC); }
"∥"|"parallel"          { return Parser::make_PARALLEL(LOC); }
"->"|"→"                { return Parser::make_ARROW(LOC); }
"<="|"≤"                { return Parser::make_LE(LOC); }
">="|"≥"                { return Parser::make_GE(LOC); }
"=="                    { return Parser::make_EQ(LOC); }
"!="|"≠"                { return Parser::make_NE(LOC); }
"<"                     { return Parser::make_LT(LOC); }
">"                     { return Parser::make_GT(LOC); }
"°"                     { return Parser::make_DEG(LOC); }

"ℜ²"|"R²"|"R^2"|"R2"  { return Parser::make_GROUP_R2(LOC); }
"ℜ"|"R"                 { return Parser::make_GROUP_R(LOC); }
"O"[ \t]*"("[ \t]*"2"[ \t]*")"|"O2"|"O"  { return Parser::make_GROUP_O(LOC); }
"e"                     { return Parser::make_GROUP_E(LOC); }
"T"                     { return Parser::make_GROUP_T(LOC); }
"Z"{DIGIT}+|"Z_"{DIGIT}+  { return Parser::make_GROUP_Z(cyclic_digits(yytext), LOC); }
"Z"{SUB}+               { return Parser::make_GROUP_Z(cyclic_digits(yytext), LOC); }

"shape"                 { return Parser::make_SHAPE(LOC); }
"wpcs"                  { return Parser::make_WPCS(LOC); }
"query"                 { return Parser::make_QUERY(LOC); }
"where"                 { return Parser::make_WHERE(LOC); }
"belief"                { return Parser::make_BELIEF(LOC); }
"uncertainty"           { return Parser::make_UNCERTAINTY(LOC); }
"robot"                 { return Parser::make_ROBOT(LOC); }
"plan"                  { return Parser::make_PLAN(LOC); }
"let"                   { return Parser::make_LET(LOC); }
"on"                    { return Parser::make_ON(LOC); }
"repeat"                { return Parser::make_REPEAT(LOC); }
"timeout"               { return Parser::make_TIMEOUT(LOC); }
"urgent"                { return Parser::make_URGENT(LOC); }
"priority"              { return Parser::make_PRIORITY(LOC); }
"when"                  { return Parser::make_WHEN(LOC); }
"if"                    { return Parser::make_IF(LOC); }
"else"                  { return Parser::make_ELSE(LOC); }
"done"                  { return Parser::make_DONE(LOC); }
"trace"                 { return Parser::make_TRACE(LOC); }
"import"                { return Parser::make_IMPORT(LOC); }
"with"                  { return Parser::make_WITH(LOC); }
"goal"                  { return Parser::make_GOAL(LOC); }
"achieve"               { return Parser::make_ACHIEVE(LOC); }
"world"                 { return Parser::make_WORLD(LOC); }
"then"                  { return Parser::make_THEN(LOC); }
"true"                  { return Parser::make_TRUE(LOC); }
"false"                 { return Parser::make_FALSE(LOC); }
"inf"|"∞"               { return Parser::make_INF(LOC); }
"and"|"∧"               { return Parser::make_AND(LOC); }
"or"|"∨"                { return Parser::make_OR(LOC); }
"not"|"¬"               { return Parser::make_NOT(LOC); }
"m"                     { return Parser::make_UNIT_M(LOC); }
"cm"                    { return Parser::make_UNIT_CM(LOC); }
"mm"                    { return Parser::make_UNIT_MM(LOC); }
"deg"                   { return Parser::make_DEG(LOC); }
"rad"                   { return Parser::make_UNIT_RAD(LOC); }

{GROUPW}("x"{GROUPW})+  {
    if (yyextra->after_open_bracket()) return yyextra->split_product_word(yytext);
    return Parser::make_IDENT(yytext, LOC);
  }
{IDSTART}{IDCHAR}*      { return Parser::make_IDENT(yytext, LOC); }

{DIGIT}+("."{DIGIT}+)?([eE][+-]?{DIGIT}+)?  {
    // At most 18 characters before the exponent; the printer never needs more
    // (format_number switches to an exponent first).
    const std::string text(yytext, static_cast<std::size_t>(yyleng));
    const std::size_t e = text.find_first_of("eE");
    const std::string mantissa = text.substr(0, e);
    if (mantissa.size() > 18) {
      yyextra->error(LOC, fmt::format("number '{}' is too long (at most 18 characters before an exponent)", yytext));
      return Parser::make_NUMBER(0.0, LOC);
    }
    if (e != std::string::npos && text.size() - text.find_first_of("0123456789", e) > 3) {
      yyextra->error(LOC, fmt::format("number '{}' is out of range (the exponent has at most 3 digits)", yytext));
      return Parser::make_NUMBER(0.0, LOC);
    }
    const double value = std::strtod(yytext, nullptr);
    const bool nonzero = mantissa.find_first_of("123456789") != std::string::npos;
    if (!std::isfinite(value) || (nonzero && value == 0.0)) {
      yyextra->error(LOC, fmt::format("number '{}' is out of range (a double holds about 1e-308 to 1e308)", yytext));
      return Parser::make_NUMBER(0.0, LOC);
    }
    return Parser::make_NUMBER(value, LOC);
  }
{DIGIT}+("."{DIGIT}+)?[eE][+-]?  {
    yyextra->error(LOC, fmt::format("malformed number '{}': digits must follow the exponent (like 1e3 or 2.5e-3)", yytext));
    return Parser::make_NUMBER(0.0, LOC);
  }
"0"[xX][0-9A-Fa-f]+|"0"[bB][01]+  {
    const bool hex = yytext[1] == 'x' || yytext[1] == 'X';
    yyextra->error(LOC, fmt::format("{} numbers like '{}' are not supported: write {} in decimal", hex ? "hexadecimal" : "binary",
                                    yytext, std::strtoull(yytext + 2, nullptr, hex ? 16 : 2)));
    return Parser::make_NUMBER(0.0, LOC);
  }
{DIGIT}+"."             {
    yyextra->error(LOC, fmt::format("malformed number '{}': a digit must follow the decimal point", yytext));
    return Parser::make_NUMBER(0.0, LOC);
  }

\"([^"\\\n]|\\.)*\"     { return Parser::make_STRING(unescape(yytext, static_cast<std::size_t>(yyleng), *yyextra), LOC); }
\"([^"\\\n]|\\.)*\\?    {
    yyextra->error(LOC, "unterminated string (a string ends with '\"' on the same line)");
    return Parser::make_STRING(std::string(yytext + 1), LOC);
  }

"("                     { return Parser::make_LPAREN(LOC); }
")"                     { return Parser::make_RPAREN(LOC); }
"["                     { return Parser::make_LBRACKET(LOC); }
"]"                     { return Parser::make_RBRACKET(LOC); }
"{"                     { return Parser::make_LBRACE(LOC); }
"}"                     { return Parser::make_RBRACE(LOC); }
","                     { return Parser::make_COMMA(LOC); }
";"                     { return Parser::make_SEMICOLON(LOC); }
":"                     { return Parser::make_COLON(LOC); }
"="                     { return Parser::make_ASSIGN(LOC); }
"."                     { return Parser::make_DOT(LOC); }
"-"                     { return Parser::make_MINUS(LOC); }
"+"                     { return Parser::make_PLUS(LOC); }
"*"                     { return Parser::make_STAR(LOC); }
"/"                     { return Parser::make_SLASH(LOC); }

{U2}|{U3}|{U4}          {
    yyextra->error(LOC, fmt::format("unexpected character '{}' (U+{:04X})", yytext, decode_utf8(yytext, yyleng)));
    LOC.step();
  }
[\x80-\xFF]             {
    yyextra->error(LOC, fmt::format("invalid UTF-8 byte 0x{:02X}", static_cast<unsigned char>(yytext[0])));
    LOC.step();
  }
[\x00-\x7F]             {
    unsigned char c = static_cast<unsigned char>(yytext[0]);
    if (c >= 0x20 && c < 0x7F)
      yyextra->error(LOC, fmt::format("unexpected character '{}'", yytext));
    else
      yyextra->error(LOC, fmt::format("unexpected control character 0x{:02X}", c));
    LOC.step();
  }

<<EOF>>                 { return Parser::make_END(LOC); }

%%

namespace wpca::lang {

Driver::Driver() {
  yyscan_t scanner = nullptr;
  if (yylex_init_extra(this, &scanner) != 0) throw std::runtime_error("cannot initialise the WP scanner");
  scanner_ = scanner;
}

Driver::~Driver() {
  auto scanner = static_cast<yyscan_t>(scanner_);
  if (buffer_) yy_delete_buffer(static_cast<YY_BUFFER_STATE>(buffer_), scanner);
  yylex_destroy(scanner);
}

void Driver::reset(const SourceFile& file, DiagnosticSink& sink, Mode mode) {
  auto scanner = static_cast<yyscan_t>(scanner_);
  if (buffer_) yy_delete_buffer(static_cast<YY_BUFFER_STATE>(buffer_), scanner);
  // A UTF-8 byte-order mark is not part of the text (the renderer skips it too).
  const std::size_t skip = has_utf8_bom(file.text) ? 3 : 0;
  buffer_ = yy_scan_bytes(file.text.data() + skip, static_cast<int>(file.text.size() - skip), scanner);
  file_ = &file;
  sink_ = &sink;
  mode_ = mode;
  start_sent_ = false;
  location_ = SourceRange{};
  location_.file = &file_->name;
  last_text_.clear();
  pending_.clear();
  last_kind_ = Parser::symbol_kind::S_YYEMPTY;
  depth_ = 0;
  program = Program{};
  unit = ExprUnit{};
}

Parser::symbol_type Driver::scan() { return wpca_scan(static_cast<yyscan_t>(scanner_)); }

}  // namespace wpca::lang
