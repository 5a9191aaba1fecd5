"""The MAVLink shell (SERIAL_CONTROL, device SERIAL_CONTROL_DEV_SHELL): a minimal NuttShell,
as PX4 opens one for QGC's MAVLink console, MAVSDK's Shell plugin and PX4's
Tools/mavlink_shell.py.  px4 profile only (ArduPilot has no MAVLink shell).

PX4 (src/modules/mavlink/mavlink_receiver.cpp handle_message_serial_control,
mavlink_main.cpp's shell output, mavlink_shell.cpp):
- only device SHELL (10) without the REPLY flag is taken; anything else is ignored (PX4
  supports no other device over MAVLink);
- the first message opens the shell, which greets with NuttShell's banner and the prompt
  "nsh> "; its `count` bytes are the shell's input (the timeout, EXCLUSIVE and BLOCKING
  flags are ignored, as PX4 ignores them);
- without the RESPOND flag the shell is closed ("no response requested, assume the shell
  is no longer used");
- output goes back in SERIAL_CONTROL with flags REPLY, device SHELL, up to 70 bytes each,
  to the client of the last input (PX4's setTargetID; pymavlink 2.4.50's SERIAL_CONTROL
  has no target fields, so it goes to that client's link only).
The shell echoes each line it reads (NSH's readline echo), runs it and prints the prompt
again.  What it knows (mavquad is not NuttX and has no PX4 modules to start):
    help                          the commands
    ver [all|hw|mcu|git|uri]      the firmware version, as AUTOPILOT_VERSION says it
    param show [NAME|PATTERN*]    parameters under PX4's names
    param set NAME VALUE          set one (refusals said, as PX4's param command)
    echo ARGS...
Anything else is "nsh: NAME: command not found", as NSH answers; control bytes other than
newline and tab are dropped, a line is cut at 256 characters (NSH's CONFIG_NSH_LINELEN is
smaller; what is cut is said), so bad input always gets a prompt back.
"""
from __future__ import annotations

import fnmatch

from pymavlink.dialects.v20 import all as mavlink

M = mavlink
DATA_LEN = 70
LINE_MAX = 256
BANNER = "\nNuttShell (NSH) NuttX-11.0.0\n"
PROMPT = "nsh> "
OUT_PER_POLL = 16


class Shell:
    def __init__(self, param_protocol, version: tuple[int, int, int]):
        self._params = param_protocol
        self._version = version
        self._open = False
        self._line = ""
        self._target = None            # sender of the last input
        self._out = bytearray()

    @property
    def busy(self) -> bool:
        return bool(self._out)

    def handle(self, msg, sender) -> None:
        if msg.device != M.SERIAL_CONTROL_DEV_SHELL or msg.flags & M.SERIAL_CONTROL_FLAG_REPLY:
            return
        self._target = sender
        if not self._open:
            self._open = True
            self._line = ""
            self._write(BANNER + PROMPT)
        count = max(0, min(int(msg.count), DATA_LEN))
        if count:
            self._feed(bytes(bytearray(msg.data))[:count])
        if not msg.flags & M.SERIAL_CONTROL_FLAG_RESPOND:
            self._open = False                    # PX4 close_shell(): the output is dropped
            self._out.clear()
            self._line = ""

    def _write(self, text: str) -> None:
        self._out += text.encode("ascii", errors="replace")

    def _feed(self, data: bytes) -> None:
        for b in data:
            ch = chr(b)
            if ch == "\n":
                line, self._line = self._line, ""
                self._write(line + "\n")          # readline's echo
                self._run(line)
                self._write(PROMPT)
            elif ch == "\t" or 32 <= b < 127:
                if len(self._line) < LINE_MAX:
                    self._line += " " if ch == "\t" else ch
                elif not self._line.endswith("\0"):
                    self._line += "\0"            # marks the cut, said when run
            elif ch == "\r":
                continue                          # a CR LF ends one line
            elif b in (8, 127):                   # backspace
                self._line = self._line[:-1]
            # other control bytes and non-ASCII bytes are dropped

    # --- commands -------------------------------------------------------------------------
    def _run(self, line: str) -> None:
        cut = line.endswith("\0")
        line = line.rstrip("\0")
        if cut:
            self._write(f"nsh: line too long: cut at {LINE_MAX} characters\n")
        words = line.split()
        if not words:
            return
        cmd, args = words[0], words[1:]
        if cmd == "help":
            self._write("help usage:  help [-v] [<cmd>]\n\n  echo   help   param  ver\n\n"
                        "Builtin Apps:\n  param  ver\n")
        elif cmd == "echo":
            self._write(" ".join(args) + "\n")
        elif cmd == "ver":
            self._ver(args)
        elif cmd == "param":
            self._param(args)
        else:
            self._write(f"nsh: {cmd}: command not found\n")

    def _ver(self, args) -> None:
        major, minor, patch = self._version
        number = major << 24 | minor << 16 | patch << 8 | 0xFF
        lines = {"hw": "HW arch: MAVQUAD_SITL",
                 "git": f"PX4 version: {major}.{minor}.{patch} 0 ({number})",
                 "mcu": "MCU: none (mavquad, a Python emulator)",
                 "uri": "Build uri: mavquad"}
        what = args[0] if args else "all"
        if what == "all":
            self._write("\n".join([lines["hw"], lines["git"], "OS: mavquad", lines["uri"]]) + "\n")
        elif what in lines:
            self._write(lines[what] + "\n")
        else:
            self._write("usage: ver {hw|mcu|git|uri|all}\n")

    def _param(self, args) -> None:
        if not args or args[0] not in ("show", "set"):
            self._write("usage: param {show [NAME|PATTERN*] | set NAME VALUE}\n")
            return
        table = self._params.wire_values()
        if args[0] == "show":
            pattern = args[1] if len(args) > 1 else "*"
            shown = 0
            self._write("Symbols: x = used, + = saved, * = unsaved\n")
            for i, (name, is_int, value, _default) in enumerate(table):
                if fnmatch.fnmatchcase(name, pattern):
                    text = str(int(value)) if is_int else f"{value:.4f}"
                    self._write(f"x   {name} [{i},{i}] : {text}\n")
                    shown += 1
            self._write(f"\n {shown}/{len(table)} parameters used.\n")
            return
        if len(args) != 3:
            self._write("usage: param set NAME VALUE\n")
            return
        name, text = args[1], args[2]
        known = {n: is_int for n, is_int, _v, _d in table}
        if name not in known:
            self._write(f"ERROR [param] Parameter {name} not found.\n")
            return
        try:
            value = float(int(text, 0)) if known[name] else float(text)
        except ValueError:
            self._write(f"ERROR [param] {text}: not a value for {name}\n")
            return
        refused = self._params.apply(name, value)
        self._write(f"ERROR [param] {refused}\n" if refused else f"  {name}: set to {text}\n")

    # --- output ---------------------------------------------------------------------------
    def poll(self) -> list:
        out = []
        while self._out and self._target is not None and len(out) < OUT_PER_POLL:
            chunk, self._out = bytes(self._out[:DATA_LEN]), self._out[DATA_LEN:]
            out.append((M.MAVLink_serial_control_message(
                M.SERIAL_CONTROL_DEV_SHELL, M.SERIAL_CONTROL_FLAG_REPLY, 0, 0, len(chunk),
                list(chunk.ljust(DATA_LEN, b"\0"))), self._target.peer))
        return out
