ret_val = [len(objects), min(3, 1), max([2, 5]), abs(-1.5), int('7'), float('2.5'), round(2.5), round(1.23456, 3), list(zip([1, 2], 'ab')), list(enumerate('xy', 1)), sum([1, 2]), any([0]), all([])]
