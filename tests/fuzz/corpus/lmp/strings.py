s = ' a,b , c '
parts = [p.strip() for p in s.split(',')] if False else s.split(',')
ret_val = '-'.join(parts).upper().replace('A', 'x')
