"""ground/connection.py: the signing key from text, the same as the vehicle's."""

from __future__ import annotations

import hashlib

import pytest

from ground.connection import signing_key
from sitl.cli import signing_key as vehicle_signing_key


def test_64_hex_digits_are_the_key_and_anything_else_is_a_hashed_passphrase():
    raw = bytes(range(32))
    assert signing_key(raw.hex()) == raw, "want the hex digits' bytes"
    assert signing_key(raw.hex().upper()) == raw, "want upper-case hex accepted"
    assert signing_key("correct horse") == hashlib.sha256(b"correct horse").digest()
    assert signing_key("abcd") == hashlib.sha256(b"abcd").digest(), "short hex is a passphrase"


@pytest.mark.parametrize("text", ["00" * 32, "ab" * 31, "sea trial 7", "ÄÖÜ"])
def test_ground_and_vehicle_make_the_same_key_of_the_same_text(text: str):
    got, want = signing_key(text), vehicle_signing_key(text)
    assert got == want, f"want the vehicle's key {want.hex()} got {got.hex()} for {text!r}"


def test_an_empty_key_is_refused_with_a_reason():
    with pytest.raises(ValueError, match="non-empty passphrase"):
        signing_key("")
