x = 3.14159
name = 'cup'
ret_val = f'{name!r}: {x:.2f} {x:>8.3f} {{}} {10:d} {0.5:.0%} {1234:,}'
