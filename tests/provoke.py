"""What the hardware loop's stop tests share: a controller that provokes a stop."""


class Provoke:
    """``inner`` with ``action(k)`` called at each tick ``k`` before its step (a sleep past
    the deadline, an exception, a SIGINT); everything else is ``inner``'s."""

    def __init__(self, inner, action):
        self.inner, self.action, self.k = inner, action, 0

    def __getattr__(self, name):
        return getattr(self.inner, name)

    def reset(self, dt):
        self.k = 0
        self.inner.reset(dt)

    def step(self, t, meas, ref):
        self.action(self.k)
        self.k += 1
        return self.inner.step(t, meas, ref)
