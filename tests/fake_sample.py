"""A stand-in for a Zenoh sample in the unit tests of subscriber callbacks (the
integration tests use real sessions): ``sample.payload.to_bytes()`` gives the bytes."""

from __future__ import annotations


class _Payload:
    def __init__(self, data: bytes) -> None:
        self.data = data

    def to_bytes(self) -> bytes:
        return self.data


class FakeSample:
    def __init__(self, data: bytes) -> None:
        self.payload = _Payload(data)
