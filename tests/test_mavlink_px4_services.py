"""PX4's log download protocol, MAVLink shell and PLAY_TUNE(_V2), in process through the
endpoint and the wire format (support.mavlink_fakes).  References: PX4
src/modules/mavlink/mavlink_log_handler.cpp, mavlink_receiver.cpp
(handle_message_serial_control, handle_message_play_tune_v2), mavlink_main.cpp (the shell's
output); MAVSDK's log_files, shell and tune plugins are the clients."""
from __future__ import annotations

import pytest
from pymavlink.dialects.v20 import all as mavlink

from firmware_sim.mavlink import extra_messages
from firmware_sim.mavlink.log_transfer import DATA_LEN
from support.mavlink_fakes import Client, Rig


class FakeLogs:
    """A FileSource: name -> bytes, with mtimes."""

    def __init__(self, files: dict[str, bytes], stamp: int = 1_800_000_000):
        self.files = dict(files)
        self.stamp = stamp

    def entries(self):
        return sorted((n, len(b)) for n, b in self.files.items())

    def read(self, name, offset, n):
        if name not in self.files:
            raise FileNotFoundError(name)
        return self.files[name][offset:offset + n]

    def mtime(self, name):
        if name not in self.files:
            raise FileNotFoundError(name)
        return self.stamp + sorted(self.files).index(name)


def _of(out, kind):
    return [m for m, _ in out if m.get_type() == kind]


def _list(rig, start=0, end=0xFFFF, client=None):
    c = client or rig.gcs
    rig.send(c.mav.log_request_list_encode(1, 1, start, end), client=c)
    return _of(rig.run(0.05, client=c), "LOG_ENTRY")


def _data(rig, log_id, ofs, count):
    rig.send(rig.gcs.mav.log_request_data_encode(1, 1, log_id, ofs, count))
    return _of(rig.run(0.2), "LOG_DATA")


LOGS = {"2026-12-16_08-00-00.tlog": bytes(range(256)) * 4 + b"tail",
        "2026-12-16_09-00-00.tlog": b"x" * 90}


# --- LOG_REQUEST_LIST ---------------------------------------------------------------------
def test_listing_numbers_logs_from_zero_oldest_first_with_size_and_mtime():
    rig = Rig("px4", log_files=FakeLogs(LOGS))
    entries = _list(rig)
    assert [(e.id, e.num_logs, e.last_log_num, e.size, e.time_utc) for e in entries] == [
        (0, 2, 2, 1028, 1_800_000_000), (1, 2, 2, 90, 1_800_000_001)]


def test_listing_a_range_sends_only_that_range():
    rig = Rig("px4", log_files=FakeLogs(LOGS))
    assert [e.id for e in _list(rig, 1, 1)] == [1]


@pytest.mark.parametrize("source", [None, FakeLogs({})])
def test_no_logs_is_one_entry_with_num_logs_zero(source):
    """MAVSDK's log_files answers NoLogfiles at num_logs 0 (instead of a 10 s timeout)."""
    rig = Rig("px4", log_files=source)
    e, = _list(rig)
    assert (e.id, e.num_logs, e.size) == (0, 0, 0)


def test_ardupilot_profile_does_not_serve_the_tlogs_as_logs():
    rig = Rig("ardupilot", log_files=FakeLogs(LOGS))
    assert _list(rig) == []


# --- LOG_REQUEST_DATA ---------------------------------------------------------------------
def test_download_returns_the_file_in_90_byte_pieces_up_to_the_listed_size():
    src = FakeLogs(LOGS)
    rig = Rig("px4", log_files=src)
    _list(rig)
    src.files["2026-12-16_08-00-00.tlog"] += b"grown after the listing"
    got = _data(rig, 0, 0, 0xFFFFFFFF)
    assert [d.ofs for d in got] == list(range(0, 1028, DATA_LEN))
    assert all(d.id == 0 for d in got)
    body = b"".join(bytes(d.data[:d.count]) for d in got)
    assert body == LOGS["2026-12-16_08-00-00.tlog"]


def test_download_of_a_chunk_stops_at_its_count():
    rig = Rig("px4", log_files=FakeLogs(LOGS))
    _list(rig)
    got = _data(rig, 0, 180, 200)
    assert [(d.ofs, d.count) for d in got] == [(180, 90), (270, 90), (360, 20)]
    assert bytes(got[0].data[:90]) == LOGS["2026-12-16_08-00-00.tlog"][180:270]


@pytest.mark.parametrize("log_id,ofs", [(2, 0), (7, 0), (0xFFFF, 0), (1, 90), (0, 5000)])
def test_a_log_that_does_not_exist_or_an_offset_past_its_end_gets_count_zero(log_id, ofs):
    rig = Rig("px4", log_files=FakeLogs(LOGS))
    _list(rig)
    d, = _data(rig, log_id, ofs, 90)
    assert (d.id, d.ofs, d.count) == (log_id, ofs, 0)
    # and the protocol still works afterwards
    assert [x.count for x in _data(rig, 1, 0, 90)] == [90]


def test_data_before_any_listing_is_ignored_as_px4_does():
    rig = Rig("px4", log_files=FakeLogs(LOGS))
    assert _data(rig, 0, 0, 90) == []


def test_request_end_stops_a_download():
    rig = Rig("px4", log_files=FakeLogs({"a.tlog": b"y" * 90_000}))
    _list(rig)
    rig.send(rig.gcs.mav.log_request_data_encode(1, 1, 0, 0, 90_000))
    first = _of(rig.poll(), "LOG_DATA")
    rig.send(rig.gcs.mav.log_request_end_encode(1, 1))
    rest = _of(rig.run(0.5), "LOG_DATA")
    assert first and rest == []


def test_log_erase_is_refused_and_said_the_files_stay():
    src = FakeLogs(LOGS)
    rig = Rig("px4", log_files=src)
    rig.send(rig.gcs.mav.log_erase_encode(1, 1))
    texts = [m.text for m in _of(rig.run(0.05), "STATUSTEXT")]
    assert any("Log erase refused" in t for t in texts)
    assert len(_list(rig)) == 2


def test_log_requests_for_another_system_are_ignored():
    rig = Rig("px4", log_files=FakeLogs(LOGS))
    rig.send(rig.gcs.mav.log_request_list_encode(7, 1, 0, 0xFFFF))
    assert _of(rig.run(0.05), "LOG_ENTRY") == []


# --- the shell ------------------------------------------------------------------------------
def _shell(rig, text: bytes, flags=None, device=mavlink.SERIAL_CONTROL_DEV_SHELL, client=None):
    c = client or rig.gcs
    if flags is None:
        flags = mavlink.SERIAL_CONTROL_FLAG_RESPOND | mavlink.SERIAL_CONTROL_FLAG_EXCLUSIVE
    data = list(text[:70].ljust(70, b"\0"))
    rig.send(c.mav.serial_control_encode(device, flags, 0, 0, min(len(text), 70), data), client=c)
    out = rig.run(0.05, client=c)
    replies = _of(out, "SERIAL_CONTROL")
    assert all(r.flags == mavlink.SERIAL_CONTROL_FLAG_REPLY and r.device == mavlink.SERIAL_CONTROL_DEV_SHELL
               for r in replies)
    return b"".join(bytes(r.data[:r.count]) for r in replies).decode()


def test_shell_greets_then_runs_a_command_and_prompts_again():
    rig = Rig("px4")
    greeting = _shell(rig, b"")
    assert "NuttShell (NSH)" in greeting and greeting.endswith("nsh> ")
    out = _shell(rig, b"ver all\n")
    assert out.startswith("ver all\n") and "PX4 version: 1.15.0" in out and out.endswith("nsh> ")


def test_shell_param_show_and_set_use_px4_names():
    rig = Rig("px4")
    _shell(rig, b"")
    assert "MIS_TAKEOFF_ALT" in _shell(rig, b"param show MIS_TAKEOFF_*\n")
    assert "set to 4.5" in _shell(rig, b"param set MIS_TAKEOFF_ALT 4.5\n")
    assert ": 4.5000" in _shell(rig, b"param show MIS_TAKEOFF_ALT\n")
    assert "not found" in _shell(rig, b"param set NO_SUCH_PARAM 1\n")
    assert "not a value" in _shell(rig, b"param set MIS_TAKEOFF_ALT abc\n")


def test_shell_input_split_over_messages_is_one_line():
    rig = Rig("px4")
    _shell(rig, b"")
    assert _shell(rig, b"ec") == ""
    out = _shell(rig, b"ho hello world\r\n")
    assert out == "echo hello world\nhello world\nnsh> "


@pytest.mark.parametrize("garbage", [b"\x00\x01\x02\xff\xfe\n", b"\x1b[A\x1b[B\n", b"rm -rf /\n",
                                     b";;;|&&\n", b"\x7f\x7f\x7f\x7f\n"])
def test_shell_garbage_gets_an_answer_and_a_prompt(garbage):
    rig = Rig("px4")
    _shell(rig, b"")
    out = _shell(rig, garbage)
    assert out.endswith("nsh> ")


def test_shell_cuts_an_overlong_line_and_says_so():
    rig = Rig("px4")
    _shell(rig, b"")
    for _ in range(5):
        assert "nsh> " not in _shell(rig, b"e" * 70)
    assert "line too long" in _shell(rig, b"\n")


def test_shell_unknown_command_is_nsh_s_answer():
    rig = Rig("px4")
    _shell(rig, b"")
    assert "nsh: commander: command not found" in _shell(rig, b"commander takeoff\n")


def test_shell_closes_without_respond_and_greets_again():
    rig = Rig("px4")
    _shell(rig, b"")
    assert _shell(rig, b"ver\n", flags=0) == ""          # PX4 close_shell(): no output
    assert "NuttShell" in _shell(rig, b"")


@pytest.mark.parametrize("device,flags", [(mavlink.SERIAL_CONTROL_DEV_GPS1, 2),
                                          (mavlink.SERIAL_CONTROL_DEV_SHELL, 1 | 2)])
def test_other_devices_and_replies_are_ignored(device, flags):
    rig = Rig("px4")
    assert _shell(rig, b"ver\n", flags=flags, device=device) == ""


def test_no_shell_in_the_ardupilot_profile():
    rig = Rig("ardupilot")
    assert _shell(rig, b"ver\n") == ""


def test_shell_answers_the_client_that_typed():
    rig = Rig("px4")
    other = Client(sysid=245, compid=190, peer="mavsdk")
    _shell(rig, b"", client=other)
    rig.send(other.mav.serial_control_encode(10, 2 | 4, 0, 0, 4, list(b"ver\n".ljust(70, b"\0"))), client=other)
    peers = [peer for m, peer in rig.ep.poll(rig.t_us) if m.get_type() == "SERIAL_CONTROL"]
    assert peers and set(peers) == {"mavsdk"}


# --- tunes ----------------------------------------------------------------------------------
def test_play_tune_v2_is_decoded_and_kept():
    rig = Rig("px4")
    msg = extra_messages.MAVLink_play_tune_v2_message(1, 1, extra_messages.TUNE_FORMAT_QBASIC1_1,
                                                      b"MFT200L4GAB-".ljust(248, b"\0"))
    rig.send(msg)
    rig.send(rig.gcs.mav.play_tune_encode(1, 1, b"L8CDE", b"FG"))
    assert rig.ep.tunes == [(1, "MFT200L4GAB-"), (1, "L8CDEFG")]
    assert rig.ep.errors_comm == 0


def test_play_tune_v2_has_the_common_xml_wire_format():
    """Bytes as MAVSDK packs them (mavlink C: format uint32 first; CRC extra 110)."""
    mav = mavlink.MAVLink(None, srcSystem=245, srcComponent=190)
    data = extra_messages.MAVLink_play_tune_v2_message(1, 1, 1, b"AB".ljust(248, b"\0")).pack(mav)
    assert data[7:10] == bytes([0x90, 0x01, 0x00])          # msgid 400, little-endian 24 bit
    assert data[10:16] == bytes([1, 0, 0, 0, 1, 1]) and data[16:18] == b"AB"
    assert mavlink.MAVLink(None).parse_buffer(data)[0].get_type() == "PLAY_TUNE_V2"
