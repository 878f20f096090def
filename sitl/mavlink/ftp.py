"""MAVFTP (FILE_TRANSFER_PROTOCOL): there are no files, so every request is NAKed at once.

Session resets and terminations are ACKed; everything else gets NAK FileNotFound (opens,
lists) or UnknownCommand, so MAVProxy and QGC fall back to PARAM_REQUEST_LIST within a
second instead of their 12 s MAVFTP time-out.
"""

from __future__ import annotations

from typing import Any

from pymavlink.dialects.v20 import ardupilotmega as mavlink

FTP_ACK, FTP_NAK = 128, 129
FTP_ERR_UNKNOWN_COMMAND, FTP_ERR_FILE_NOT_FOUND = 7, 10


def nak(msg: Any) -> Any:
    """The reply to one FILE_TRANSFER_PROTOCOL request (None for an opcode-0 "none")."""
    req = bytes(msg.payload)
    seq, session, opcode = int.from_bytes(req[0:2], "little"), req[2], req[3]
    if opcode == 0:
        return None
    reply = bytearray(251)
    reply[0:2] = ((seq + 1) % 65536).to_bytes(2, "little")
    reply[2], reply[5] = session, opcode
    if opcode in (1, 2):  # TerminateSession, ResetSessions
        reply[3] = FTP_ACK
    else:
        reply[3], reply[4] = FTP_NAK, 1
        reply[12] = FTP_ERR_FILE_NOT_FOUND if opcode in (3, 4, 11) else FTP_ERR_UNKNOWN_COMMAND
    return mavlink.MAVLink_file_transfer_protocol_message(
        0, msg.get_srcSystem(), msg.get_srcComponent(), list(reply))  # fmt: skip
