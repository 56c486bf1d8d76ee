a = []
a.append(a)
b = {}
b['x'] = b
