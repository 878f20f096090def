"""ground/texts.py: the vehicle's texts in order, chunks joined, each with its time."""

from __future__ import annotations

from dataclasses import dataclass

from ground.texts import CHUNK_BYTES, TextLog, VehicleText


@dataclass
class Msg:
    """What a STATUSTEXT gives the log (pymavlink's field names)."""

    text: str | bytes
    severity: int = 6
    id: int = 0
    chunk_seq: int = 0


def test_single_texts_keep_their_order_time_and_severity():
    log = TextLog()
    log.add(1.5, Msg("Mission: 1 WP"))
    log.add(2.0, Msg(b"Fence breached\x00\x00", severity=4))
    assert log.since(0) == [VehicleText(1.5, 6, "Mission: 1 WP"),
                            VehicleText(2.0, 4, "Fence breached")]  # fmt: skip
    assert log.count == 2
    assert log.since(1) == [VehicleText(2.0, 4, "Fence breached")], "want only the new ones"
    assert log.since(2) == []
    assert log.since(1)[0].level == "WARNING"


def test_a_chunked_text_is_joined_and_counts_from_its_first_chunk():
    long = "x" * CHUNK_BYTES + "the end"
    log = TextLog()
    log.add(3.0, Msg(long[:CHUNK_BYTES], id=7, chunk_seq=0))
    assert log.since(0) == [], "want nothing until the text is whole"
    log.add(3.1, Msg(long[CHUNK_BYTES:], id=7, chunk_seq=1))
    assert log.since(0) == [VehicleText(3.0, 6, long)]


def test_a_full_last_chunk_ends_with_the_next_text_which_comes_after_it():
    exact = "y" * (2 * CHUNK_BYTES)
    log = TextLog()
    log.add(1.0, Msg(exact[:CHUNK_BYTES], id=3))
    log.add(1.0, Msg(exact[CHUNK_BYTES:], id=3))
    assert log.since(0) == [], "a full chunk may have more behind it"
    log.add(2.0, Msg("next"))
    assert [t.text for t in log.since(0)] == [exact, "next"]


def test_only_the_latest_texts_are_kept_numbers_go_on():
    log = TextLog(limit=3)
    for i in range(5):
        log.add(float(i), Msg(f"t{i}"))
    assert log.count == 5
    assert [t.text for t in log.since(0)] == ["t2", "t3", "t4"], "want the oldest dropped"
    assert [t.text for t in log.since(4)] == ["t4"]
