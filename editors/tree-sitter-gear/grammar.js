/**
 * Tree-sitter grammar for `.gear` models, written from the pest grammar of the `gear`
 * compiler (grammar/gear.pest). The pest grammar decides what a model means; this one
 * is for editors (highlighting, folding, structure) and accepts the same files.
 *
 * One difference of method: pest binds a unit to its number only when the word after
 * the number is not followed by `=` (`teeth = 20  module = 2 mm`: `module` is the next
 * property, not a unit). Tree-sitter cannot look ahead that far while lexing, so a unit's
 * first word is an identifier and the parser keeps both readings (the `conflicts` below,
 * resolved by GLR): the one that meets `=` fails.
 */

const PREC = { add: 1, mul: 2, neg: 3 };

const commaSep1 = (rule) => seq(rule, repeat(seq(',', rule)), optional(','));

module.exports = grammar({
  name: 'gear',

  extras: ($) => [/\s/, '\uFEFF', $.comment],

  word: ($) => $.identifier,

  conflicts: ($) => [[$.quantity]],

  rules: {
    source_file: ($) => repeat($._statement),

    _statement: ($) => choice($.param_declaration, $.template_declaration, $.use_statement, $.item),

    param_declaration: ($) =>
      seq('param', field('name', $.identifier), '=', field('value', $._expression)),

    template_declaration: ($) =>
      seq(
        'template',
        field('name', $.identifier),
        field('parameters', $.template_parameters),
        field('body', $.template_body),
      ),

    template_parameters: ($) => seq('(', optional(commaSep1($.identifier)), ')'),

    template_body: ($) => seq('{', repeat(choice($.use_statement, $.item)), '}'),

    use_statement: ($) => seq('use', field('template', $.identifier), field('arguments', $.arguments)),

    item: ($) => seq(field('kind', $.identifier), field('name', $._name), field('body', $.block)),

    block: ($) => seq('{', repeat($.property), '}'),

    property: ($) => seq(field('key', $.identifier), '=', field('value', $._expression)),

    _expression: ($) => choice($.binary_expression, $.unary_expression, $._primary),

    binary_expression: ($) =>
      choice(
        ...[
          ['+', PREC.add],
          ['-', PREC.add],
          ['*', PREC.mul],
          ['/', PREC.mul],
        ].map(([op, p]) =>
          prec.left(p, seq(field('left', $._expression), field('operator', op), field('right', $._expression))),
        ),
      ),

    unary_expression: ($) => prec(PREC.neg, seq('-', field('operand', $._expression))),

    _primary: ($) =>
      choice($.call, $.quantity, $.list, $.string, $._name, $.parenthesized_expression),

    parenthesized_expression: ($) => seq('(', $._expression, ')'),

    call: ($) => seq(field('function', $.identifier), field('arguments', $.arguments)),

    arguments: ($) => seq('(', optional(commaSep1($.argument)), ')'),

    argument: ($) => seq(optional(seq(field('name', $.identifier), '=')), field('value', $._expression)),

    list: ($) => seq('[', optional(commaSep1($.list_entry)), ']'),

    list_entry: ($) => seq(optional(seq(field('name', $._name), '=')), field('value', $._expression)),

    string: (_) => token(seq('"', /[^"\n\r]*/, '"')),

    // A number and, on the same line in pest, its unit: `1.24e8 N/m`, `20 mm`, `90°`.
    quantity: ($) => seq(field('number', $.number), optional(field('unit', $.unit))),

    number: (_) => /\d+(\.\d*)?([eE][+-]?\d+)?/,

    // The first word of a unit, then (without whitespace) its exponent and further
    // factors: `kg*m^2`, `N*s/m`, `s^-1`.
    unit: ($) => seq(choice(alias($.identifier, $.unit_symbol), $._unit_symbol), optional($._unit_tail)),

    _unit_symbol: (_) => /[A-Za-zµ°]*[µ°][A-Za-zµ°]*/,

    _unit_tail: (_) =>
      token.immediate(
        choice(
          seq(/\^-?\d+/, repeat(seq(/[*\/]/, /[A-Za-zµ°]+/, optional(/\^-?\d+/)))),
          repeat1(seq(/[*\/]/, /[A-Za-zµ°]+/, optional(/\^-?\d+/))),
        ),
      ),

    _name: ($) => choice($.identifier, $.interpolated_name),

    // A name with template parameters in braces: `{p}_upper`, `{p}`.
    interpolated_name: (_) =>
      token(seq(repeat(/[A-Za-z0-9_]/), repeat1(seq(/\{[A-Za-z_][A-Za-z0-9_]*\}/, repeat(/[A-Za-z0-9_]/))))),

    identifier: (_) => /[A-Za-z_][A-Za-z0-9_]*/,

    comment: (_) => token(seq('//', /[^\r\n]*/)),
  },
});
