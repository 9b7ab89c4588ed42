/* The WP grammar (docs/language.md). Actions only build AST values; checking
   is a separate pass (sema.cpp). */
%require "3.8"
%language "c++"
%skeleton "lalr1.cc"
%header
%define api.namespace {wpca::lang}
%define api.parser.class {Parser}
%define api.value.type variant
%define api.token.constructor
%define api.location.type {wpca::lang::SourceRange}
%define parse.error detailed
%locations
%param {Driver& driver}

%code requires {
#include <memory>
#include <string>
#include <utility>
#include <vector>
#include "wpca/wplang/ast.hpp"
namespace wpca::lang { class Driver; }
// Keep the file pointer when bison computes a rule's range.
#define YYLLOC_DEFAULT(Current, Rhs, N)                          \
  do {                                                           \
    if (N) {                                                     \
      (Current).file = YYRHSLOC(Rhs, 1).file;                    \
      (Current).begin = YYRHSLOC(Rhs, 1).begin;                  \
      (Current).end = YYRHSLOC(Rhs, N).end;                      \
    } else {                                                     \
      (Current).file = YYRHSLOC(Rhs, 0).file;                    \
      (Current).begin = (Current).end = YYRHSLOC(Rhs, 0).end;    \
    }                                                            \
  } while (false)
}

%code {
#include <algorithm>
#include <fmt/format.h>
#include "driver.hpp"
namespace wpca::lang {
inline Parser::symbol_type yylex(Driver& driver) { return driver.next_token(); }
namespace {
Value make_value(Value::Kind kind, const SourceRange& range) {
  Value v;
  v.kind = kind;
  v.range = range;
  return v;
}
Value make_arith(Value lhs, std::string op, Value rhs, const SourceRange& range) {
  Value v = make_value(Value::Kind::Arith, range);
  v.text = std::move(op);
  v.items.push_back(std::move(lhs));
  v.items.push_back(std::move(rhs));
  return v;
}

Value with_unit(Value v, Unit unit, const SourceRange& range) {
  v.unit = unit;
  v.range.end = range.end;
  return v;
}
// Conditions nest at most this deep (not/and/or/parentheses), so every
// recursive pass over them is bounded.
constexpr std::uint32_t kMaxConditionDepth = 200;

// `a and b and c` is one And of three terms: chains of any length stay flat.
// A condition deeper than the limit is reported once (depth kMax + 1 marks
// "already reported") and its excess is dropped.
Expr make_nary(Driver& driver, Expr::Kind kind, Expr a, Expr b, const SourceRange& range) {
  const bool reported = a.depth > kMaxConditionDepth || b.depth > kMaxConditionDepth;
  Expr e;
  if (a.kind == kind) {
    e = std::move(a);
  } else {
    e.kind = kind;
    e.depth = a.depth + 1;
    e.args.push_back(std::move(a));
  }
  e.range = range;
  if (std::max(e.depth, b.depth + 1) > kMaxConditionDepth) {
    if (!reported) driver.error(range, fmt::format("condition nested more than {} deep", kMaxConditionDepth));
    e.depth = kMaxConditionDepth + 1;
    return e;
  }
  e.depth = std::max(e.depth, b.depth + 1);
  e.args.push_back(std::move(b));
  return e;
}
std::unique_ptr<Decl> make_decl(std::string name, const SourceRange& name_range, const SourceRange& range, DeclBody body) {
  return std::make_unique<Decl>(Decl{std::move(name), name_range, range, std::move(body)});
}
}  // namespace
}  // namespace wpca::lang
}

%token END 0 "end of file"
%token START_PROGRAM START_EXPRESSION
%token WREATH "≀ (wreath)" TIMES "×" PERP "⟂" PARALLEL "∥" ARROW "->"
%token LE "<=" GE ">=" EQ "==" NE "!=" LT "<" GT ">"
%token GROUP_E "e" GROUP_R "R" GROUP_R2 "R2" GROUP_O "O" GROUP_T "T"
%token <std::string> GROUP_Z "Zn"
%token SHAPE "shape" WPCS "wpcs" QUERY "query" WHERE "where" BELIEF "belief"
%token UNCERTAINTY "uncertainty" ROBOT "robot" PLAN "plan" PRIORITY "priority"
%token WHEN "when" IF "if" ELSE "else" DONE "done" TRACE "trace" WITH "with"
%token ON "on" REPEAT "repeat" TIMEOUT "timeout" URGENT "urgent"
%token LET "let" IMPORT "import" GOAL "goal" ACHIEVE "achieve" WORLD "world" THEN "then"
%token TRUE "true" FALSE "false" INF "inf" AND "and" OR "or" NOT "not"
%token UNIT_M "m" UNIT_CM "cm" UNIT_MM "mm" DEG "deg" UNIT_RAD "rad"
%token <std::string> IDENT "identifier" STRING "string"
%token <double> NUMBER "number"
%token LPAREN "(" RPAREN ")" LBRACKET "[" RBRACKET "]" LBRACE "{" RBRACE "}"
%token COMMA "," SEMICOLON ";" COLON ":" ASSIGN "=" DOT "." MINUS "-" PLUS "+" STAR "*" SLASH "/"

%type <std::unique_ptr<Decl>> decl
%type <WpExpr> wp
%type <WpGroup> group atom
%type <std::vector<WpGroup>> product
%type <std::string> opt_tag dotted comp_kind opt_type target param_type
%type <std::vector<Annotation>> opt_annotations annotation_list
%type <Annotation> annotation
%type <Value> value sum scaled cmp_sum cmp_scaled cmp_lhs cmp_lhs_scaled term simple_term number opt_paren_args call
%type <std::vector<Value>> value_list opt_values opt_args arg_list
%type <Value> arg
%type <Unit> unit opt_unit
%type <Expr> cond cond_and cond_not cond_atom
%type <std::optional<Expr>> opt_when
%type <std::optional<Value>> opt_uncertainty
%type <std::string> cmp_op prop_name
%type <std::vector<Component>> components
%type <Component> component
%type <std::vector<Property>> properties
%type <Property> property
%type <std::unique_ptr<PlanDecl>> plan_items
%type <State> state
%type <State> body
%type <Branch> branch
%type <std::vector<Action>> actions
%type <Action> action
%type <std::vector<Param>> opt_plan_params plan_params
%type <Param> plan_param
%type <std::optional<Timeout>> opt_timeout

%start start

%%

start
  : START_PROGRAM program
  | START_EXPRESSION wp      { driver.unit.wp = std::move($2); driver.unit.range = @2; }
  | START_EXPRESSION STRING  { driver.unit.wpcs = std::move($2); driver.unit.range = @2; }
  ;

program
  : %empty
  | program decl             { driver.add(std::move(*$2)); }
  | program error SEMICOLON  { yyerrok; }
  ;

decl
  : IMPORT STRING SEMICOLON
      { $$ = make_decl("", @2, @$, ImportDecl{$2, @2}); }
  | SHAPE IDENT ASSIGN wp SEMICOLON
      { $$ = make_decl($2, @2, @$, ShapeDecl{std::move($4)}); }
  | WPCS IDENT ASSIGN STRING SEMICOLON
      { $$ = make_decl($2, @2, @$, WpcsDecl{$4, @4}); }
  | QUERY IDENT ASSIGN wp WHERE cond SEMICOLON
      { $$ = make_decl($2, @2, @$, QueryDecl{std::move($4), std::move($6)}); }
  | BELIEF IDENT COLON IDENT ASSIGN value opt_uncertainty SEMICOLON
      { $$ = make_decl($2, @2, @$, BeliefDecl{$4, @4, std::move($6), std::move($7)}); }
  | ROBOT IDENT LBRACE components RBRACE
      { $$ = make_decl($2, @2, @$, RobotDecl{std::move($4)}); }
  | PLAN IDENT opt_plan_params LBRACE plan_items RBRACE
      { $5->params = std::move($3); $$ = make_decl($2, @2, @$, std::move(*$5)); }
  | GOAL IDENT PRIORITY value ACHIEVE IDENT opt_when SEMICOLON
      { $$ = make_decl($2, @2, @$, GoalDecl{std::move($4), $6, @6, std::move($7)}); }
  | WORLD IDENT LBRACE components RBRACE
      { $$ = make_decl($2, @2, @$, WorldDecl{std::move($4)}); }
  ;

opt_uncertainty
  : %empty               { $$ = std::nullopt; }
  | UNCERTAINTY value    { $$ = std::move($2); }
  ;

opt_when
  : %empty               { $$ = std::nullopt; }
  | WHEN cond            { $$ = std::move($2); }
  ;

/* ---- WP expressions (G_wp, §2.1) ---- */

wp
  : group                { $$.groups.push_back(std::move($1)); $$.range = @$; }
  | wp WREATH group      { $$ = std::move($1); $$.groups.push_back(std::move($3)); $$.range = @$; }
  ;

group
  : atom opt_tag opt_annotations
      { $$ = std::move($1); $$.tag = std::move($2); $$.annotations = std::move($3); $$.range = @$; }
  ;

atom
  : GROUP_E    { $$.kind = GroupKind::Identity; $$.range = @$; }
  | GROUP_R    { $$.kind = GroupKind::Translation; $$.range = @$; }
  | GROUP_R2   { $$.kind = GroupKind::Translation2; $$.range = @$; }
  | GROUP_Z    { $$.kind = GroupKind::Cyclic; $$.digits = std::move($1); $$.range = @$; }
  | GROUP_O    { $$.kind = GroupKind::Rotation; $$.range = @$; }
  | GROUP_T    { $$.kind = GroupKind::FiniteTranslation; $$.range = @$; }
  | LBRACKET product RBRACKET
      {
        // [R x R] is the spelling of R2 (DESIGN §4.1).
        const auto plain_r = [](const WpGroup& g) {
          return g.kind == GroupKind::Translation && g.tag.empty() && g.annotations.empty();
        };
        if ($2.size() == 2 && plain_r($2[0]) && plain_r($2[1])) {
          $$.kind = GroupKind::Translation2;
        } else {
          $$.kind = GroupKind::Product;
          $$.factors = std::move($2);
        }
        $$.range = @$;
      }
  ;

product
  : group cross group    { $$.push_back(std::move($1)); $$.push_back(std::move($3)); }
  | product cross group  { $$ = std::move($1); $$.push_back(std::move($3)); }
  ;

cross
  : TIMES
  | IDENT  { if ($1 != "x") driver.error(@1, "expected 'x' or '×' between the factors of a direct product, found '" + $1 + "'"); }
  ;

opt_tag
  : %empty       { }
  | COLON IDENT  { $$ = $2; }
  ;

opt_annotations
  : %empty                          { }
  | LBRACE annotation_list RBRACE   { $$ = std::move($2); }
  ;

annotation_list
  : annotation                       { $$.push_back(std::move($1)); }
  | annotation_list COMMA annotation { $$ = std::move($1); $$.push_back(std::move($3)); }
  ;

annotation
  : IDENT COLON value   { $$ = Annotation{$1, std::move($3), @$}; }
  ;

/* ---- values ---- */

value
  : sum               { $$ = std::move($1); }
  | value THEN sum
      {
        if ($1.kind == Value::Kind::Chain) {
          $$ = std::move($1);
        } else {
          $$ = make_value(Value::Kind::Chain, @$);
          $$.items.push_back(std::move($1));
        }
        $$.items.push_back(std::move($3));
        $$.range = @$;
      }
  ;

/* Arithmetic on quantities (issue 21 §1): + - bind looser than * /, both
   left to right; sema checks the units (anywhere but in plan arguments and
   comparisons it is an error). */
sum
  : scaled             { $$ = std::move($1); }
  | sum PLUS scaled    { $$ = make_arith(std::move($1), "+", std::move($3), @$); }
  | sum MINUS scaled   { $$ = make_arith(std::move($1), "-", std::move($3), @$); }
  ;

scaled
  : term               { $$ = std::move($1); }
  | scaled STAR term   { $$ = make_arith(std::move($1), "*", std::move($3), @$); }
  | scaled SLASH term  { $$ = make_arith(std::move($1), "/", std::move($3), @$); }
  ;

term
  : simple_term  { $$ = std::move($1); }
  | wp           { $$ = make_value(Value::Kind::Wp, @$); $$.wp.push_back(std::move($1)); }
  | number IDENT NUMBER
      {
        // The second number unsigned: `5 x - 3` is then arithmetic's, not a size's (no size is negative).
        if ($2 != "x") driver.error(@2, "expected 'x' in a size like '512 x 424', found '" + $2 + "'");
        $$ = make_value(Value::Kind::Size, @$);
        $$.items.push_back(std::move($1));
        Value height = make_value(Value::Kind::Number, @3);
        height.number = $3;
        $$.items.push_back(std::move(height));
      }
  | number IDENT
      {
        if ($2 == "x")
          driver.error(@$, "a size needs two positive numbers, like '512 x 424'");
        else if ($2.size() > 1 && $2[0] == 'x' && $2.find_first_not_of("0123456789", 1) == std::string::npos)
          driver.error(@$, "write a size with spaces around 'x', like '512 x 424'");
        else
          driver.error(@2, "unknown unit '" + $2 + "' (lengths: m, cm, mm; angles: deg, rad)");
        $$ = std::move($1);
      }
  ;

simple_term
  : number opt_unit                   { $$ = with_unit(std::move($1), $2, @$); }
  | LPAREN value_list RPAREN opt_unit
      { $$ = make_value(Value::Kind::Tuple, @$); $$.items = std::move($2); $$.unit = $4; }
  | LBRACKET opt_values RBRACKET opt_unit
      { $$ = make_value(Value::Kind::List, @$); $$.items = std::move($2); $$.unit = $4; }
  | dotted       { $$ = make_value(Value::Kind::Name, @$); $$.text = std::move($1); }
  | call         { $$ = std::move($1); }
  | MINUS dotted
      {
        // -standoff: the name times -1 (the units stay the name's).
        Value name = make_value(Value::Kind::Name, @2);
        name.text = std::move($2);
        Value minus_one = make_value(Value::Kind::Number, @1);
        minus_one.number = -1;
        $$ = make_arith(std::move(name), "*", std::move(minus_one), @$);
      }
  | MINUS call
      {
        Value minus_one = make_value(Value::Kind::Number, @1);
        minus_one.number = -1;
        $$ = make_arith(std::move($2), "*", std::move(minus_one), @$);
      }
  | STRING       { $$ = make_value(Value::Kind::String, @$); $$.text = std::move($1); }
  | TRUE         { $$ = make_value(Value::Kind::Bool, @$); $$.flag = true; }
  | FALSE        { $$ = make_value(Value::Kind::Bool, @$); $$.flag = false; }
  | INF          { $$ = make_value(Value::Kind::Inf, @$); }
  | WORLD        { $$ = make_value(Value::Kind::Name, @$); $$.text = "world"; }
  | ROBOT        { $$ = make_value(Value::Kind::Name, @$); $$.text = "robot"; }
  ;

call
  : IDENT LPAREN opt_args RPAREN
      { $$ = make_value(Value::Kind::Call, @$); $$.text = std::move($1); $$.items = std::move($3); }
  ;

opt_paren_args
  : %empty                      { $$ = make_value(Value::Kind::Call, @$); }
  | LPAREN opt_args RPAREN      { $$ = make_value(Value::Kind::Call, @$); $$.items = std::move($2); }
  ;

/* A call's arguments: values, or an inline query (issue 21 §2), bounded
   by the parentheses: exists(O wr R where radius < 0.5 m). */
opt_args
  : %empty     { }
  | arg_list   { $$ = std::move($1); }
  ;

arg_list
  : arg                   { $$.push_back(std::move($1)); }
  | arg_list COMMA arg    { $$ = std::move($1); $$.push_back(std::move($3)); }
  ;

arg
  : value      { $$ = std::move($1); }
  | wp WHERE cond
      {
        $$ = make_value(Value::Kind::Wp, @$);
        $$.wp.push_back(std::move($1));
        $$.where.push_back(std::move($3));
      }
  ;

number
  : NUMBER        { $$ = make_value(Value::Kind::Number, @$); $$.number = $1; }
  | MINUS NUMBER  { $$ = make_value(Value::Kind::Number, @$); $$.number = -$2; }
  ;

dotted
  : IDENT             { $$ = std::move($1); }
  | dotted DOT IDENT  { $$ = std::move($1) + "." + $3; }
  ;

opt_values
  : %empty       { }
  | value_list   { $$ = std::move($1); }
  ;

value_list
  : value                   { $$.push_back(std::move($1)); }
  | value_list COMMA value  { $$ = std::move($1); $$.push_back(std::move($3)); }
  ;

opt_unit
  : %empty  { $$ = Unit::None; }
  | unit    { $$ = $1; }
  ;

unit
  : UNIT_M    { $$ = Unit::Metre; }
  | UNIT_CM   { $$ = Unit::Centimetre; }
  | UNIT_MM   { $$ = Unit::Millimetre; }
  | DEG       { $$ = Unit::Degree; }
  | UNIT_RAD  { $$ = Unit::Radian; }
  ;

/* ---- conditions ---- */

cond
  : cond_and              { $$ = std::move($1); }
  | cond OR cond_and      { $$ = make_nary(driver, Expr::Kind::Or, std::move($1), std::move($3), @$); }
  ;

cond_and
  : cond_not                  { $$ = std::move($1); }
  | cond_and AND cond_not     { $$ = make_nary(driver, Expr::Kind::And, std::move($1), std::move($3), @$); }
  ;

cond_not
  : cond_atom          { $$ = std::move($1); }
  | NOT cond_not
      {
        if ($2.depth >= kMaxConditionDepth) {
          if ($2.depth == kMaxConditionDepth) driver.error(@1, fmt::format("condition nested more than {} deep", kMaxConditionDepth));
          $$ = std::move($2);
          $$.depth = kMaxConditionDepth + 1;
        } else {
          $$.kind = Expr::Kind::Not;
          $$.depth = $2.depth + 1;
          $$.args.push_back(std::move($2));
          $$.range = @$;
        }
      }
  ;

cond_atom
  : LPAREN cond RPAREN       { $$ = std::move($2); }
  | IDENT opt_paren_args
      {
        $$.kind = Expr::Kind::Value;
        $2.text = std::move($1);
        $2.range = @$;
        $$.operands.push_back(std::move($2));
        $$.range = @$;
      }
  | prop_name cmp_op cmp_sum
      {
        $$.kind = Expr::Kind::Compare;
        Value lhs = make_value(Value::Kind::Name, @1);
        lhs.text = std::move($1);
        $$.operands.push_back(std::move(lhs));
        $$.operands.push_back(std::move($3));
        $$.op = std::move($2);
        $$.range = @$;
      }
  | cmp_lhs cmp_op cmp_sum
      {
        $$.kind = Expr::Kind::Compare;
        $$.operands.push_back(std::move($1));
        $$.operands.push_back(std::move($3));
        $$.op = std::move($2);
        $$.range = @$;
      }
  ;

/* A comparison's sides: arithmetic on simple terms (an action may follow
   the right side: `if d < 0.5 m nothing -> done`); the left side starts
   with a call (a bare name is a query property). */
cmp_lhs
  : cmp_lhs_scaled                 { $$ = std::move($1); }
  | cmp_lhs PLUS cmp_scaled        { $$ = make_arith(std::move($1), "+", std::move($3), @$); }
  | cmp_lhs MINUS cmp_scaled       { $$ = make_arith(std::move($1), "-", std::move($3), @$); }
  ;

cmp_lhs_scaled
  : call                               { $$ = std::move($1); }
  | cmp_lhs_scaled STAR simple_term    { $$ = make_arith(std::move($1), "*", std::move($3), @$); }
  | cmp_lhs_scaled SLASH simple_term   { $$ = make_arith(std::move($1), "/", std::move($3), @$); }
  ;

cmp_sum
  : cmp_scaled                     { $$ = std::move($1); }
  | cmp_sum PLUS cmp_scaled        { $$ = make_arith(std::move($1), "+", std::move($3), @$); }
  | cmp_sum MINUS cmp_scaled       { $$ = make_arith(std::move($1), "-", std::move($3), @$); }
  ;

cmp_scaled
  : simple_term                    { $$ = std::move($1); }
  | cmp_scaled STAR simple_term    { $$ = make_arith(std::move($1), "*", std::move($3), @$); }
  | cmp_scaled SLASH simple_term   { $$ = make_arith(std::move($1), "/", std::move($3), @$); }
  ;

prop_name
  : IDENT         { $$ = std::move($1); }
  | UNCERTAINTY   { $$ = "uncertainty"; }
  ;

cmp_op
  : LT { $$ = "<"; } | LE { $$ = "<="; } | GT { $$ = ">"; } | GE { $$ = ">="; }
  | EQ { $$ = "=="; } | NE { $$ = "!="; } | PERP { $$ = "perp"; } | PARALLEL { $$ = "parallel"; }
  ;

/* ---- robots and worlds ---- */

components
  : %empty                { }
  | components component  { $$ = std::move($1); $$.push_back(std::move($2)); }
  | components error RBRACE { $$ = std::move($1); yyerrok; }
  ;

component
  : comp_kind IDENT opt_type LBRACE properties RBRACE
      { $$ = Component{std::move($1), std::move($2), std::move($3), std::move($5), @$}; }
  ;

comp_kind
  : IDENT    { $$ = std::move($1); }
  | SHAPE    { $$ = "shape"; }
  ;

opt_type
  : %empty       { }
  | COLON IDENT  { $$ = std::move($2); }
  ;

properties
  : %empty                   { }
  | properties property      { $$ = std::move($1); $$.push_back(std::move($2)); }
  | properties error SEMICOLON { $$ = std::move($1); yyerrok; }
  ;

property
  : IDENT COLON value SEMICOLON   { $$ = Property{std::move($1), std::move($3), @$}; }
  ;

/* ---- plans (§3.6.7) ---- */

/* `plan approach(standoff: length = 1 m, tries: number = 3)` (issue 21 §1). */
opt_plan_params
  : %empty                      { }
  | LPAREN RPAREN               { }
  | LPAREN plan_params RPAREN   { $$ = std::move($2); }
  ;

plan_params
  : plan_param                      { $$.push_back(std::move($1)); }
  | plan_params COMMA plan_param    { $$ = std::move($1); $$.push_back(std::move($3)); }
  ;

plan_param
  : IDENT COLON param_type               { $$ = Param{std::move($1), @1, std::move($3), @3, std::nullopt, @$}; }
  | IDENT COLON param_type ASSIGN value  { $$ = Param{std::move($1), @1, std::move($3), @3, std::move($5), @$}; }
  ;

param_type
  : IDENT    { $$ = std::move($1); }
  | BELIEF   { $$ = "belief"; }
  ;

plan_items
  : %empty                                { $$ = std::make_unique<PlanDecl>(); }
  | plan_items PRIORITY value SEMICOLON
      {
        $$ = std::move($1);
        if ($$->priority) $$->repeated_priorities.push_back(std::move($3));  // sema reports it
        else $$->priority = std::move($3);
      }
  | plan_items WHEN cond SEMICOLON
      {
        $$ = std::move($1);
        if ($$->when) $$->repeated_whens.push_back(std::move($3));  // sema reports it
        else $$->when = std::move($3);
      }
  | plan_items LET IDENT ASSIGN value SEMICOLON
      {
        $$ = std::move($1);
        SourceRange from_let = @2;
        from_let.end = @6.end;
        $$->lets.push_back(Binding{std::move($3), @3, std::move($5), from_let});
      }
  | plan_items ON IDENT ARROW target SEMICOLON
      {
        $$ = std::move($1);
        SourceRange from_on = @2;  // `on` to `;`, not the plan items before it
        from_on.end = @6.end;
        $$->handlers.push_back(Handler{std::move($3), @3, std::move($5), @5, from_on});
      }
  | plan_items URGENT SEMICOLON
      { $$ = std::move($1); $$->urgent = true; $$->urgent_ranges.push_back(@2); }
  | plan_items state                      { $$ = std::move($1); $$->states.push_back(std::move($2)); }
  | plan_items error SEMICOLON            { $$ = std::move($1); yyerrok; }
  ;

state
  : IDENT COLON body opt_timeout SEMICOLON
      {
        $$ = std::move($3);
        std::reverse($$.guards.begin(), $$.guards.end());  // body collects them last first
        $$.name = std::move($1);
        $$.timeout = std::move($4);
        $$.range = @$;
      }
  ;

/* `... -> s1 timeout 5 s -> s9;` (issue 21 §3). */
opt_timeout
  : %empty  { }
  | TIMEOUT number IDENT ARROW target
      { $$ = Timeout{std::move($2), std::move($3), @3, std::move($5), @5, @$}; }
  ;

body
  : branch                    { $$.otherwise = std::move($1); }
  | IF cond branch ELSE body
      {
        // Appended (not inserted at the front): an else-if chain stays linear.
        $$ = std::move($5);
        $$.guards.push_back(Guard{std::move($2), std::move($3)});
      }
  ;

branch
  : ARROW target           { $$.target = std::move($2); $$.target_range = @2; $$.range = @$; }
  | actions ARROW target   { $$.actions = std::move($1); $$.target = std::move($3); $$.target_range = @3; $$.range = @$; }
  ;

target
  : IDENT   { $$ = std::move($1); }
  | DONE    { $$ = "done"; }
  ;

actions
  : action                 { $$.push_back(std::move($1)); }
  | actions COMMA action   { $$ = std::move($1); $$.push_back(std::move($3)); }
  ;

action
  : IDENT opt_paren_args
      { $$.kind = Action::Kind::Call; $$.call = std::move($2); $$.call.text = std::move($1); $$.call.range = @$; $$.range = @$; }
  | TRACE wp WITH IDENT
      { $$.kind = Action::Kind::Trace; $$.wp.push_back(std::move($2)); $$.actuator = std::move($4); $$.range = @$; }
  | TRACE IDENT WITH IDENT
      { $$.kind = Action::Kind::Trace; $$.shape = std::move($2); $$.shape_range = @2; $$.actuator = std::move($4); $$.range = @$; }
  | REPEAT number LBRACE actions RBRACE
      { $$.kind = Action::Kind::Repeat; $$.call = std::move($2); $$.body = std::move($4); $$.range = @$; }
  ;

%%

void wpca::lang::Parser::error(const location_type& range, const std::string& message) {
  driver.error(range, message);
}
