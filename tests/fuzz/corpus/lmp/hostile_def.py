def f():
    return 1
class A: pass
lambda: 1
