"""MAVLink FTP, just enough to say "no": the vehicle has no file system.

MAVProxy and QGC's ArduPilot plugin first try to fetch `@PARAM/param.pck` over FTP; a NAK
with FileNotFound to the open makes them fall back to PARAM_REQUEST_LIST at once (MAVLINK.md,
Parameters).  Session resets and terminations are ACKed (nothing to close); every other
operation is NAKed so no client waits for a timeout.  The payload layout is pymavlink's
(mavftp_op.FTP_OP); only the header is read here.
"""
from __future__ import annotations

import struct

from pymavlink import mavftp_op as op
from pymavlink.dialects.v20 import all as mavlink

HEADER = struct.Struct("<HBBBBBBI")     # seq, session, opcode, size, req_opcode, burst, pad, offset
PAYLOAD_LEN = 251

ERR_FAIL = 1
ERR_INVALID_SESSION = 4
ERR_UNKNOWN_COMMAND = 7
ERR_FILE_NOT_FOUND = 10

_OPENS = (op.OP_OpenFileRO, op.OP_OpenFileWO, op.OP_CreateFile, op.OP_ListDirectory,
          op.OP_RemoveFile, op.OP_RemoveDirectory, op.OP_CalcFileCRC32, op.OP_TruncateFile,
          op.OP_Rename, op.OP_CreateDirectory)
_SESSION_OPS = (op.OP_ReadFile, op.OP_BurstReadFile, op.OP_WriteFile)


def reply(msg, sender) -> mavlink.MAVLink_file_transfer_protocol_message | None:
    """The answer to one FILE_TRANSFER_PROTOCOL request, or None for a malformed one."""
    payload = bytes(bytearray(msg.payload))
    if len(payload) < HEADER.size:
        return None
    seq, session, opcode, _size, _req, _burst, _pad, offset = HEADER.unpack_from(payload)
    if opcode in (op.OP_Ack, op.OP_Nack):
        return None                           # a reply, not a request: not for us to answer
    if opcode in (op.OP_TerminateSession, op.OP_ResetSessions):
        answer = op.FTP_OP((seq + 1) & 0xFFFF, session, op.OP_Ack, 0, opcode, 0, 0)
    else:
        if opcode in _OPENS:
            error = ERR_FILE_NOT_FOUND
        elif opcode in _SESSION_OPS:
            error = ERR_INVALID_SESSION        # no open can have succeeded
        else:
            error = ERR_UNKNOWN_COMMAND
        answer = op.FTP_OP((seq + 1) & 0xFFFF, session, op.OP_Nack, 1, opcode, 0, offset,
                           bytearray([error]))
    data = answer.pack()
    data += bytes(PAYLOAD_LEN - len(data))
    return mavlink.MAVLink_file_transfer_protocol_message(0, sender.sysid, sender.compid, list(data))
