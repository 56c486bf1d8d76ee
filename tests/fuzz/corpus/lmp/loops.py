t = 0
for i in range(10):
    if i % 2:
        continue
    elif i > 7:
        break
    else:
        t += i
ret_val = t
