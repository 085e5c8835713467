# Copyright 2026 The Lunar Lander Service Authors.
"""StreamOwner: what every env class that owns live gRPC streams to lander-server shares."""


class StreamOwner:
    """Mixin (first among the bases): a context manager whose exit calls close(), and refusal
    to be pickled or copied, since the streams cannot cross into another process."""

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
        return False

    def __reduce_ex__(self, protocol):
        raise TypeError(
            f"{type(self).__name__} cannot be pickled or copied: it owns live gRPC streams to "
            f"lander-server. Pass the address and options to the other process (or a function "
            f"that makes the env) and make a new env there.")
