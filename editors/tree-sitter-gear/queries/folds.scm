; Folding: item blocks, template bodies, long lists and argument lists.
[
  (block)
  (template_body)
  (list)
  (arguments)
] @fold
