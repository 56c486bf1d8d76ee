x = ().__class__.__bases__[0]
