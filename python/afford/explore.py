"""placeholder"""


def explore(*args, **kwargs):
    raise NotImplementedError
