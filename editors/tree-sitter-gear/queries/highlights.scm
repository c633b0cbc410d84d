; Highlighting for .gear models. Earlier patterns take precedence.

(comment) @comment
(string) @string
(number) @number
(unit) @type.builtin

["param" "template" "use"] @keyword

(item kind: (identifier) @type)
(item name: (identifier) @variable)
(item name: (interpolated_name) @variable)
(param_declaration name: (identifier) @constant)
(template_declaration name: (identifier) @function)
(template_parameters (identifier) @variable.parameter)
(use_statement template: (identifier) @function)
(property key: (identifier) @property)
(call function: (identifier) @function.builtin)
(argument name: (identifier) @variable.parameter)
(list_entry name: (identifier) @label)
(interpolated_name) @string.special

(identifier) @variable

["=" "+" "-" "*" "/"] @operator
["(" ")" "[" "]" "{" "}"] @punctuation.bracket
"," @punctuation.delimiter
