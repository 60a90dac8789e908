"""Storage of the POSIX firmware that fails safe (docs/reliability.md).

Two copies (FILE and FILE.copy2, each with a sequence number and a CRC-32): no single
corruption (a flipped bit, a truncation, a missing file) loses the parameters, the mission,
the origin or the signing key; every bit of a real image is tried against the port's copy
decoder (firmware/ports/posix/store_copies.c, compiled here), a sample of them against the
firmware itself. A stored image that cannot be used locks signing until a key is set. A
storage that cannot be read or written is named (path and reason) on stderr and in
STATUSTEXT on TCP and UDP, at boot and on each failed save; a symlink, a device node or a
folder is never replaced; a stale FILE.tmp is removed.
"""

from __future__ import annotations

import ctypes
import os
import random
import shutil
import socket
import stat
import subprocess
import time
from pathlib import Path
from typing import Any

import pytest
from fw_harness import REPO, FirmwareProcess, connect, mavlink, read_param, wait_msg
from pymavlink import mavutil

KEY = bytes(range(1, 33))
REAL = mavlink.MAV_PARAM_TYPE_REAL32
WPS = [(10.0, 0.0, 2.0), (10.0, 10.0, 2.0), (-3.25, 7.5, 0.0)]
ORIGIN = (473977420, 85455940, 488000)


def now_ts() -> int:
    return int((time.time() - 1420070400) * 100_000)


def texts(conn: Any, until, timeout: float = 20.0, values: list[Any] | None = None) -> list[str]:
    """STATUSTEXTs (chunks joined by id) until until(texts) holds or timeout; the PARAM_VALUEs
    read meanwhile go to values (when given)."""
    got: list[str] = []
    chunks: dict[int, list[str]] = {}
    end = time.monotonic() + timeout
    while time.monotonic() < end and not until(got):
        m = conn.recv_match(type=["STATUSTEXT", "PARAM_VALUE"], blocking=True, timeout=max(0.01, end - time.monotonic()))
        if m is None:
            continue
        if m.get_type() == "PARAM_VALUE":
            if values is not None:
                values.append(m)
            continue
        if m.id == 0:
            got.append(m.text)
            continue
        chunks.setdefault(m.id, []).append(m.text)
        if len(m.text) < 50:  # the last chunk of a text
            got.append("".join(chunks.pop(m.id)))
    return got


def udp_station() -> tuple[Any, int]:
    """A pymavlink UDP station on a free port (the firmware's --udp-out)."""
    probe = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    probe.bind(("127.0.0.1", 0))
    port = probe.getsockname()[1]
    probe.close()
    return mavutil.mavlink_connection(f"udpin:127.0.0.1:{port}", dialect="auvmpc", source_system=254), port


def has(sub: str):
    return lambda ts: any(sub in t for t in ts)


def upload(conn: Any) -> None:
    conn.mav.mission_count_send(1, 1, len(WPS), 0)
    while True:
        m = wait_msg(conn, ["MISSION_REQUEST_INT", "MISSION_ACK"])
        assert m is not None, "upload stalled"
        if m.get_type() == "MISSION_ACK":
            assert m.type == mavlink.MAV_MISSION_ACCEPTED
            return
        x, y, z = WPS[m.seq]
        conn.mav.mission_item_int_send(1, 1, m.seq, mavlink.MAV_FRAME_LOCAL_NED, mavlink.MAV_CMD_NAV_WAYPOINT,
                                       0, 1, 0.0, 0.0, 0.0, 0.0, round(x * 1e4), round(y * 1e4), z, 0)


def keyed_image(folder: Path) -> Path:
    """A real storage: key, a parameter, the origin and a mission, written by the firmware."""
    storage = folder / "fw.storage"
    fw = FirmwareProcess(storage)
    conn = connect(fw)
    try:
        conn.setup_signing(KEY, sign_outgoing=True)
        conn.mav.setup_signing_send(1, 1, list(KEY), now_ts())
        assert has("key set")(texts(conn, has("key set"), 3.0))
        conn.mav.param_set_send(1, 1, b"SPI_RADIUS", 12.5, REAL)
        assert wait_msg(conn, "PARAM_VALUE", cond=lambda m: m.param_id == "SPI_RADIUS").param_value == 12.5
        conn.mav.set_gps_global_origin_send(1, *ORIGIN, 0)
        assert wait_msg(conn, "GPS_GLOBAL_ORIGIN", timeout=20.0) is not None
        upload(conn)
    finally:
        conn.close()
        assert fw.stop() == 0
    return storage


def check_everything_kept(storage: Path) -> None:
    """The firmware on that storage: keyed, SPI_RADIUS 12.5, the origin and the 3 items."""
    fw = FirmwareProcess(storage)
    conn = connect(fw)
    try:
        conn.setup_signing(KEY, sign_outgoing=False)
        conn.mav.param_set_send(1, 1, b"SPI_RADIUS", 20.0, REAL)  # unsigned: refused when keyed
        assert wait_msg(conn, "PARAM_VALUE", timeout=0.5, cond=lambda m: m.param_id == "SPI_RADIUS") is None
        conn.mav.signing.sign_outgoing = True
        assert read_param(conn, "SPI_RADIUS").param_value == 12.5
        conn.mav.command_long_send(1, 1, mavlink.MAV_CMD_REQUEST_MESSAGE, 0,
                                   mavlink.MAVLINK_MSG_ID_GPS_GLOBAL_ORIGIN, 0, 0, 0, 0, 0, 0)
        o = wait_msg(conn, "GPS_GLOBAL_ORIGIN", timeout=20.0)
        assert o is not None and (o.latitude, o.longitude) == ORIGIN[:2]
        conn.mav.mission_request_list_send(1, 1, 0)
        count = wait_msg(conn, "MISSION_COUNT")
        assert count is not None and count.count == len(WPS)
    finally:
        conn.close()
        fw.stop()


@pytest.fixture(scope="module")
def pristine(tmp_path_factory) -> Path:
    return keyed_image(tmp_path_factory.mktemp("pristine"))


def copy_storage(src: Path, dst: Path) -> Path:
    dst.mkdir(parents=True, exist_ok=True)
    for f in src.parent.iterdir():
        shutil.copy(f, dst / f.name)
    return dst / src.name


def test_both_copies_are_written(pristine: Path) -> None:
    a, b = pristine.read_bytes(), Path(str(pristine) + ".copy2").read_bytes()
    assert a == b and a[:4] == b"AUVS"
    assert not list(pristine.parent.glob("*.tmp"))  # no temporary file at any time


def single_corruptions(n0: int, n1: int) -> list[tuple[str, int, int]]:
    """(what, file, value): 8 bit flips at random offsets of each file (seeded), truncations, removals."""
    rng = random.Random(22)
    cases = [("flip", f, rng.randrange((n0 if f == 0 else n1) * 8)) for f in (0, 1) for _ in range(8)]
    cases += [("truncate", f, n) for f in (0, 1) for n in (0, 5, 16, (n0 // 2), n0 - 1)]
    cases += [("remove", 0, 0), ("remove", 1, 0)]
    return cases


@pytest.mark.parametrize("case", single_corruptions(673, 673)[::1], ids=lambda c: f"{c[0]}-{c[1]}-{c[2]}")
def test_a_single_corruption_loses_nothing(pristine: Path, tmp_path: Path, case) -> None:
    what, f, v = case
    storage = copy_storage(pristine, tmp_path)
    target = storage if f == 0 else Path(str(storage) + ".copy2")
    data = bytearray(target.read_bytes())
    if what == "flip":
        v %= len(data) * 8
        data[v // 8] ^= 1 << (v % 8)
        target.write_bytes(bytes(data))
    elif what == "truncate":
        target.write_bytes(bytes(data[:min(v, len(data) - 1)]))
    else:
        target.unlink()
    check_everything_kept(storage)
    # The start repaired the bad copy: both are whole again.
    assert storage.read_bytes()[4:] != b"" and storage.read_bytes() == Path(str(storage) + ".copy2").read_bytes()


def build_decoder(tmp_path: Path) -> ctypes.CDLL:
    lib = tmp_path / "store_copies.so"
    subprocess.run(["cc", "-std=c99", "-O1", "-shared", "-fPIC", "-I", str(REPO / "firmware/app"),
                    str(REPO / "firmware/ports/posix/store_copies.c"), "-o", str(lib)], check=True)
    return ctypes.CDLL(str(lib))


class StoreFile(ctypes.Structure):
    _fields_ = [("bytes", ctypes.c_char_p), ("n", ctypes.c_size_t), ("present", ctypes.c_bool),
                ("unreadable", ctypes.c_bool)]


class StorePick(ctypes.Structure):
    _fields_ = [("copy", ctypes.c_int), ("off", ctypes.c_size_t), ("len", ctypes.c_size_t),
                ("seq", ctypes.c_uint32), ("valid", ctypes.c_uint8), ("bad", ctypes.c_uint8),
                ("legacy", ctypes.c_bool)]


def test_every_bit_flip_and_truncation_of_a_real_image_keeps_a_copy(pristine: Path, tmp_path: Path) -> None:
    lib = build_decoder(tmp_path)
    files = [pristine.read_bytes(), Path(str(pristine) + ".copy2").read_bytes()]
    image = files[0][16:]

    def pick(a: bytes, b: bytes, present=(True, True)) -> StorePick:
        arr = (StoreFile * 2)(StoreFile(a, len(a), present[0], False), StoreFile(b, len(b), present[1], False))
        out = StorePick()
        lib.store_copies_pick(arr, ctypes.byref(out))
        return out

    ok = pick(*files)
    assert (ok.valid, ok.bad) == (2, 0) and files[ok.copy][ok.off:ok.off + ok.len] == image
    cases = 0
    for f in (0, 1):
        for bit in range(len(files[f]) * 8):
            bad = bytearray(files[f])
            bad[bit // 8] ^= 1 << (bit % 8)
            pair = [files[0], files[1]]
            pair[f] = bytes(bad)
            p = pick(*pair)
            assert (p.copy, p.valid, p.bad) == (1 - f, 1, 1), (f, bit)
            assert pair[p.copy][p.off:p.off + p.len] == image
            cases += 1
        for n in range(len(files[f])):
            pair = [files[0], files[1]]
            pair[f] = files[f][:n]
            p = pick(*pair)
            assert (p.copy, p.valid, p.bad) == (1 - f, 1, 1), (f, n)
            cases += 1
        p = pick(*files, present=(f == 1, f == 0))  # one file missing
        assert (p.copy, p.valid, p.bad) == (1 - f, 1, 1)
    assert cases == 2 * 9 * len(files[0])


@pytest.fixture
def short_dir() -> Any:
    """A directory with a short path of its own: the firmware's reason for a lost storage
    is bounded (96 characters with the file's path), and a deep tmp_path (pytest-xdist's
    per-worker one) would cut the reason off behind the path."""
    import tempfile

    d = Path(tempfile.mkdtemp(prefix="st", dir="/tmp"))
    yield d
    shutil.rmtree(d, ignore_errors=True)


def test_both_copies_lost_locks_signing_until_a_key_is_set(pristine: Path, short_dir: Path) -> None:
    storage = copy_storage(pristine, short_dir)
    for p in (storage, Path(str(storage) + ".copy2")):
        data = bytearray(p.read_bytes())
        data[100] ^= 0x10
        p.write_bytes(bytes(data))
    u, port = udp_station()
    fw = FirmwareProcess(storage, extra=["--udp-out", f"127.0.0.1:{port}"])
    conn = connect(fw)
    try:
        got = texts(conn, lambda ts: has("storage lost")(ts) and has("signing locked")(ts))
        assert has("storage lost")(got) and has("signing locked")(got), got
        assert any(str(storage) in t and "corrupt" in t for t in got), got  # path and reason
        assert has("storage lost")(texts(u, has("storage lost")))  # ... on UDP too
        # Unsigned changes are refused; reading stays open.
        conn.mav.param_set_send(1, 1, b"SPI_RADIUS", 20.0, REAL)
        assert wait_msg(conn, "PARAM_VALUE", timeout=0.7, cond=lambda m: m.param_id == "SPI_RADIUS") is None
        conn.mav.command_long_send(1, 1, mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 0, 1, 0, 0, 0, 0, 0, 0)
        assert wait_msg(conn, "COMMAND_ACK", timeout=0.7) is None
        assert read_param(conn, "SPI_RADIUS").param_value == 10.0  # the defaults are in force
        # A zero key cannot unlock.
        conn.mav.setup_signing_send(1, 1, [0] * 32, 0)
        assert has("zero key")(texts(conn, has("zero key"), 3.0))
        # The recovery path: a key, sent unsigned.
        new_key = bytes(32 * [9])
        conn.mav.setup_signing_send(1, 1, list(new_key), now_ts())
        assert has("lock lifted")(texts(conn, has("lock lifted"), 3.0))
        conn.setup_signing(new_key, sign_outgoing=True)
        conn.mav.param_set_send(1, 1, b"SPI_RADIUS", 20.0, REAL)
        assert wait_msg(conn, "PARAM_VALUE", cond=lambda m: m.param_id == "SPI_RADIUS").param_value == 20.0
    finally:
        conn.close()
        u.close()
        fw.stop()
    assert "corrupt" in fw.proc.stderr.read()


def unusable(kind: str, tmp_path: Path) -> tuple[str, str]:
    """A storage path that cannot be written, and a word of the reason."""
    if kind == "folder":
        (tmp_path / "d").mkdir()
        return str(tmp_path / "d"), "directory"
    if kind == "missing-folder":
        return str(tmp_path / "nowhere" / "fw.storage"), "folder missing"
    if kind == "empty":
        return "", "empty storage path"
    if kind == "device":
        dev = tmp_path / "full"
        try:
            os.mknod(dev, stat.S_IFCHR | 0o666, os.makedev(1, 7))  # a node of /dev/full's kind, our own
        except (PermissionError, OSError):
            pytest.skip("cannot make a device node here")
        return str(dev), "character device"
    # read-only folder: a mode that root ignores; root gets a read-only file system's folder
    if os.geteuid() != 0:
        ro = tmp_path / "ro"
        ro.mkdir()
        ro.chmod(0o555)
        return str(ro / "fw.storage"), "Permission denied"
    return "/proc/auvmpc-fw.storage", "cannot"


@pytest.mark.parametrize("kind", ["folder", "missing-folder", "empty", "device", "read-only"])
def test_a_storage_that_cannot_be_written_is_named_everywhere(kind: str, tmp_path: Path) -> None:
    path, why = unusable(kind, tmp_path)
    before = os.lstat(path) if path and os.path.lexists(path) else None
    u, port = udp_station()
    fw = FirmwareProcess(path, extra=["--udp-out", f"127.0.0.1:{port}"])  # type: ignore[arg-type] # "" stays ""
    conn = connect(fw)
    try:
        got = texts(conn, has("cannot be written"))  # at boot (repeated for stations that join later)
        assert any("cannot be written" in t and why in t for t in got), got
        assert has("cannot be written")(texts(u, has("cannot be written")))
        conn.mav.param_set_send(1, 1, b"SPI_RADIUS", 12.5, REAL)
        # A STATUSTEXT says it was not stored; the answer shows the value in force (RAM).
        values: list[Any] = []
        got = texts(conn, lambda ts: has("NOT stored")(ts) and any(v.param_id == "SPI_RADIUS" for v in values),
                    3.0, values)
        assert has("save failed")(got) and has("SPI_RADIUS: in force, NOT stored")(got), got
        assert [v.param_value for v in values if v.param_id == "SPI_RADIUS"] == [12.5]
    finally:
        conn.close()
        u.close()
        fw.stop()
    err = fw.proc.stderr.read()
    assert why in err and (path or '""') in err, err
    if before is not None:  # never replaced
        after = os.lstat(path)
        assert (stat.S_IFMT(after.st_mode), after.st_ino) == (stat.S_IFMT(before.st_mode), before.st_ino)
    assert not list(tmp_path.rglob("*.tmp"))


def test_a_symlink_is_written_through(tmp_path: Path) -> None:
    real = tmp_path / "data" / "real.storage"
    real.parent.mkdir()
    link = tmp_path / "fw.storage"
    link.symlink_to(real)
    fw = FirmwareProcess(link)
    conn = connect(fw)
    try:
        conn.mav.param_set_send(1, 1, b"SPI_RADIUS", 12.5, REAL)
        assert wait_msg(conn, "PARAM_VALUE", cond=lambda m: m.param_id == "SPI_RADIUS").param_value == 12.5
    finally:
        conn.close()
        fw.stop()
    assert link.is_symlink() and os.readlink(link) == str(real)
    assert real.read_bytes()[:4] == b"AUVS"
    fw = FirmwareProcess(link)
    conn = connect(fw)
    try:
        assert read_param(conn, "SPI_RADIUS").param_value == 12.5
    finally:
        conn.close()
        fw.stop()


def test_a_stale_temporary_file_is_removed_at_start(tmp_path: Path) -> None:
    storage = tmp_path / "fw.storage"
    stale = tmp_path / "fw.storage.tmp"
    stale.write_bytes(b"half a save")
    fw = FirmwareProcess(storage)
    conn = connect(fw)
    conn.close()
    fw.stop()
    assert not stale.exists()
    assert "fw.storage.tmp" in fw.proc.stderr.read()


def test_an_image_of_the_former_single_file_format_still_loads(tmp_path: Path, pristine: Path) -> None:
    storage = tmp_path / "fw.storage"
    storage.write_bytes(pristine.read_bytes()[16:])  # the bare image, as the former firmware wrote it
    check_everything_kept(storage)
