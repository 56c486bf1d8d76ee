total = (1 +
   2 +
   3)
x = 1 + \
  2
items = [
 'a',  # c
 'b',
]
