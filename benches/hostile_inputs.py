#!/usr/bin/env python3
"""Runs the `beobot` binary on a battery of careless and hostile inputs and tabulates what
each gets: a clear error, a correct result, or a defect (panic, crash, hang, over 1 GB, or a
silently wrong answer).

Usage: python3 benches/hostile_inputs.py target/release/beobot [--keep DIR]
Standard library only; makes its inputs in a temporary folder (PNG and JPEG inputs are made by
the binary's own test images in testdata/ and by byte surgery, so no imaging library is needed).
Exit status 1 if any case is a defect.
"""
import os, random, resource, socket, struct, subprocess, sys, tempfile, time, zlib

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
FRAME = os.path.join(ROOT, "examples/assets/frames/Seq05VD_f03420.jpg")
FRAME2 = os.path.join(ROOT, "examples/assets/frames/Seq05VD_f03900.jpg")
MAP = os.path.join(ROOT, "testdata/planning/arena.map")
HOKUYO = os.path.join(ROOT, "testdata/hw/hokuyo/example_utm_30lx.rx.bin")
NMEA = os.path.join(ROOT, "testdata/hw/gps_nmea/bu353s4.log")
LIMIT_S = 30
LIMIT_KB = 1 << 20  # 1 GB


def png(w, h, rgb=(90, 120, 150), fake_rows=None):
    """A PNG of w x h pixels of one color (zlib makes huge uniform images tiny)."""
    def chunk(t, d):
        return struct.pack(">I", len(d)) + t + d + struct.pack(">I", zlib.crc32(t + d) & 0xFFFFFFFF)
    row = b"\x00" + bytes(rgb) * w
    z = zlib.compressobj(9)
    data = b"".join(z.compress(row) for _ in range(h if fake_rows is None else fake_rows)) + z.flush()
    return (b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, 8, 2, 0, 0, 0))
            + chunk(b"IDAT", data) + chunk(b"IEND", b""))


def ppm(w, h, fill=128):
    return b"P6\n%d %d\n255\n" % (w, h) + bytes([fill]) * (w * h * 3)


def jpeg_with_size(src, w, h):
    """The JPEG `src` with its frame header (SOF0/SOF2) declaring w x h."""
    b = bytearray(src)
    i = 2
    while i + 9 < len(b):
        if b[i] != 0xFF:
            i += 1
            continue
        m = b[i + 1]
        if m in (0xC0, 0xC1, 0xC2):
            b[i + 5:i + 7] = struct.pack(">H", h)
            b[i + 7:i + 9] = struct.pack(">H", w)
            return bytes(b)
        i += 2 + struct.unpack(">H", b[i + 2:i + 4])[0]
    raise ValueError("no SOF")


class Battery:
    def __init__(self, beobot, tmp):
        self.beobot, self.tmp, self.rows = beobot, tmp, []

    def path(self, name, data=None):
        p = os.path.join(self.tmp, name)
        if data is not None:
            with open(p, "wb") as f:
                f.write(data)
        return p

    def case(self, cls, name, args, expect="error", check=None):
        """expect: 'error' (non-zero exit with an `error:` line), 'ok' (exit 0) or None
        (either, as long as it is quick, bounded and says why when it fails); `check` gets
        (returncode, stdout, stderr) and returns None or a defect description."""
        t0 = time.time()
        cmd = ["/usr/bin/time", "-f", "%M", self.beobot, *args]
        # Its own session, so that a hang is killed with everything it started; 3 GB of
        # address space at most, so that a runaway allocation fails instead of swamping the host.
        p = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, stdin=subprocess.DEVNULL,
                             start_new_session=True,
                             preexec_fn=lambda: resource.setrlimit(resource.RLIMIT_AS, (3 << 30, 3 << 30)))
        try:
            stdout, stderr = p.communicate(timeout=LIMIT_S)
            r = subprocess.CompletedProcess(cmd, p.returncode, stdout, stderr)
            wall = time.time() - t0
            err = r.stderr.decode(errors="replace")
            lines = err.strip().splitlines()
            kb = int(lines[-1]) if lines and lines[-1].isdigit() else 0
            err = "\n".join(lines[:-1])
            out = r.stdout.decode(errors="replace")
            code = r.returncode
            if "panicked" in err or code == 101:
                got = "panic"
            elif code < 0 or "Command terminated by signal" in err or "memory allocation" in err:
                got = "crash"
            elif kb > LIMIT_KB:
                got = "over 1 GB"
            elif code == 0:
                got = "ok"
            elif "error" in err:
                got = "error"
            else:
                got = "exit %d, no message" % code
            if got in ("ok", "error") and expect is not None and got != expect:
                got = "wrong: %s, expected %s" % (got, expect)
            elif check and got in ("ok", "error") and (expect is None or got == expect):
                bad = check(code, out, err)
                if bad:
                    got = "wrong: " + bad
        except subprocess.TimeoutExpired:
            os.killpg(p.pid, 9)
            p.communicate()
            wall, kb, err, got = LIMIT_S, 0, "", "hang"
        first = next((l for l in err.splitlines() if "error" in l or "note" in l), "")
        self.rows.append((cls, name, got, wall, kb, first[:110]))

    def report(self):
        bad = 0
        for cls in sorted({r[0] for r in self.rows}):
            rows = [r for r in self.rows if r[0] == cls]
            counts = {}
            for r in rows:
                k = r[2] if r[2] in ("ok", "error") else "DEFECT"
                counts[k] = counts.get(k, 0) + 1
            print(f"\n## class {cls}: {len(rows)} inputs: " + ", ".join(f"{v} {k}" for k, v in sorted(counts.items())))
            for r in rows:
                mark = "  " if r[2] in ("ok", "error") else "!!"
                bad += mark == "!!"
                print(f"{mark} {r[1][:46]:46} {r[2][:30]:30} {r[3]:6.2f}s {r[4] // 1024:5d} MB  {r[5]}")
        print(f"\n{len(self.rows)} inputs, {bad} defects")
        return bad


def main():
    beobot = os.path.abspath(sys.argv[1])
    keep = sys.argv[sys.argv.index("--keep") + 1] if "--keep" in sys.argv else None
    tmp = keep or tempfile.mkdtemp(prefix="beobot-hostile-")
    os.makedirs(tmp, exist_ok=True)
    b = Battery(beobot, tmp)
    frame = open(FRAME, "rb").read()
    image_subs = ["saliency", "gist", "road", "segment", "keypoints", "pipeline"]

    # Class 1: pixel budgets.
    big = b.path("big10k.png", png(10000, 10000))
    header_only = b.path("header.ppm", b"P6\n100000 100000\n255\n")
    lie = b.path("lie.png", png(60000, 60000, fake_rows=1))
    jbig = b.path("big.jpg", jpeg_with_size(frame, 65500, 65500))
    for sub in image_subs:
        for p in (big, header_only, lie, jbig):
            # 10000 x 10000 is exactly the budget of the subcommands that shrink first.
            shrinking = sub in ("saliency", "gist", "road", "pipeline")
            b.case(1, f"{sub} {os.path.basename(p)}", [sub, p], expect="ok" if p == big and shrinking else "error")
    for p in (big, header_only):
        b.case(1, f"match {os.path.basename(p)} x2", ["match", p, p])
    b.case(1, "saliency --max-side 0", ["saliency", "--max-side", "0", FRAME])
    b.case(1, "gist --max-side 0", ["gist", "--max-side", "0", FRAME])
    b.case(1, "saliency --max-side 10^6", ["saliency", "--max-side", "1000000", FRAME])
    b.case(1, "segment --max-pixels 0", ["segment", "--max-pixels", "0", FRAME])
    b.case(1, "segment --max-pixels -1", ["segment", "--max-pixels=-1", FRAME])
    b.case(1, "road --work-width 0", ["road", "--work-width", "0", FRAME])
    b.case(1, "road --work-width 10^9", ["road", "--work-width", "1000000000", FRAME])
    tall = b.path("tall.png", png(64, 60000))
    wide = b.path("wide.png", png(60000, 64))
    for sub in image_subs:
        b.case(1, f"{sub} 64x60000", [sub, tall], expect="error" if sub == "pipeline" else None)
        b.case(1, f"{sub} 60000x64", [sub, wide], expect="error" if sub == "pipeline" else None)
    one = b.path("one.png", png(1, 1))
    for sub in image_subs:
        b.case(1, f"{sub} 1x1", [sub, one], expect="error" if sub == "pipeline" else None)
    zero = b.path("zero.ppm", b"P6\n0 0\n255\n")
    for sub in image_subs:
        b.case(1, f"{sub} 0x0", [sub, zero])

    # Class 2: sizes and parameters taken from input.
    b.case(2, "map 10^8 x 10^8 header", ["plan", "--map", b.path("huge.map", b"type octile\nheight 100000000\nwidth 100000000\nmap\n..\n"), "--scen", b.path("e.scen", b"version 1\n")])
    b.case(2, "map usize::MAX header", ["plan", "--map", b.path("max.map", b"type octile\nheight 18446744073709551615\nwidth 18446744073709551615\nmap\n"), "--scen", b.path("e.scen")])
    b.case(2, "map height 0", ["plan", "--map", b.path("zero.map", b"type octile\nheight 0\nwidth 0\nmap\n"), "--scen", b.path("e.scen")], expect="error")
    b.case(2, "map width -3", ["plan", "--map", b.path("neg.map", b"type octile\nheight 2\nwidth -3\nmap\n...\n...\n"), "--scen", b.path("e.scen")])
    b.case(2, "map rows short", ["plan", "--map", b.path("short.map", b"type octile\nheight 3\nwidth 3\nmap\n...\n.\n"), "--scen", b.path("e.scen")])
    b.case(2, "scen coords 10^20", ["plan", "--map", MAP, "--scen", b.path("big.scen", b"version 1\n0\tarena.map\t49\t49\t100000000000000000000\t1\t2\t2\t1\n")])
    b.case(2, "scen NaN length", ["plan", "--map", MAP, "--scen", b.path("nan.scen", b"version 1\n0\tarena.map\t49\t49\t1\t1\t2\t2\tNaN\n")])
    b.case(2, "plan --map /dev/zero", ["plan", "--map", "/dev/zero"])
    b.case(2, "plan --map dir", ["plan", "--map", tmp])
    for flag, v in [("--sigma", "1e9"), ("--sigma", "NaN"), ("--sigma", "-1"), ("--sigma", "inf"),
                    ("--k", "NaN"), ("--k", "-5"), ("--k", "1e38"), ("--min-size", "18446744073709551615")]:
        expect = None if (flag, v) in [("--k", "1e38"), ("--min-size", "18446744073709551615")] else "error"
        b.case(2, f"segment {flag} {v}", ["segment", f"{flag}={v}", FRAME], expect=expect)
    for flag, v in [("--threshold", "1e30"), ("--seed", "18446744073709551615")]:
        b.case(2, f"match {flag} {v}", ["match", f"{flag}={v}", FRAME, FRAME2], expect="ok")

    # Class 3: decoders on garbage, linear time.
    for proto, extra in [("nmea", []), ("scip", []), ("gx2", []), ("gx2", ["--wired"]), ("pni", []), ("pni", ["--tcm2"])]:
        for label, data in [("1 MB of A", b"A" * (1 << 20)), ("10 MB of 0x00", b"\x00" * (10 << 20)),
                            ("10 MB of 0xFF", b"\xff" * (10 << 20)), ("4 MB random", random.Random(1).randbytes(4 << 20)),
                            ("4 MB of $ and ,", b"$," * (2 << 20)), ("4 MB of LF", b"\n" * (4 << 20))]:
            name = "g-" + "".join(c if c.isalnum() else "_" for c in label) + ".bin"
            p = os.path.join(tmp, name) if os.path.exists(os.path.join(tmp, name)) else b.path(name, data)
            b.case(3, f"decode {proto}{''.join(' ' + e for e in extra)} {label}", ["decode", proto, *extra, p], expect="ok")
    b.case(3, "decode scip /dev/null", ["decode", "scip", "/dev/null"], expect="ok")
    b.case(3, "decode nmea dir", ["decode", "nmea", tmp])
    def sum_line(s):
        return s + ";" + chr((sum(s.encode()) & 0x3F) + 0x30) + "\n"
    afrt = ("PP\n00P\n" + "".join(sum_line(kv) for kv in [
        "MODL:UTM-30LX", "DMIN:23", "DMAX:60000", "ARES:1440", "AMIN:0", "AMAX:1080",
        "AFRT:4294967295", "SCAN:2400"]) + "\n").encode()
    def afrt_check(code, out, err):
        import json
        for line in out.splitlines():
            r = json.loads(line)
            bad = [a for a in r.get("angles_rad", []) if abs(a) > 7]
            if bad:
                return f"angles of {bad[0]:.3g} rad"
        return None
    b.case(3, "decode scip AFRT 4294967295", ["decode", "scip", b.path("afrt.bin", afrt + open(HOKUYO, "rb").read())], expect="ok", check=afrt_check)

    # Class 4: the folder walk.
    w = os.path.join(tmp, "walk")
    os.makedirs(os.path.join(w, "sub"), exist_ok=True)
    for n in ("a.jpg", "sub/b.jpg"):
        with open(os.path.join(w, n), "wb") as f:
            f.write(frame)
    for link, target in [("l1", "."), ("l2", "."), ("sub/up", ".."), ("broken.jpg", "nothing.jpg"), ("alias.jpg", "a.jpg")]:
        if not os.path.lexists(os.path.join(w, link)):
            os.symlink(target, os.path.join(w, link))
    fifo = os.path.join(w, "fifo.png")
    if not os.path.exists(fifo):
        os.mkfifo(fifo)
    sock = os.path.join(w, "sock.jpg")
    if not os.path.exists(sock):
        s = socket.socket(socket.AF_UNIX)
        s.bind(sock)
    def two_records(code, out, err):
        n = sum(1 for l in out.splitlines() if l.startswith("{"))
        return None if n == 2 else f"{n} records, expected 2"
    for sub in ("gist", "saliency", "road", "segment", "keypoints", "pipeline"):
        b.case(4, f"{sub} walk with cycles, fifo, socket", [sub, w], expect="ok", check=two_records)
    deep = os.path.join(tmp, "deep")
    d = deep
    for i in range(300):
        d = os.path.join(d, "d")
    os.makedirs(d, exist_ok=True)
    with open(os.path.join(d, "x.jpg"), "wb") as f:
        f.write(frame)
    b.case(4, "gist 300-deep folder", ["gist", deep], expect="ok")
    for sub in ("gist", "segment"):
        b.case(4, f"{sub} fifo named", [sub, fifo])
        b.case(4, f"{sub} /dev/zero", [sub, "/dev/zero"])
        b.case(4, f"{sub} /dev/null", [sub, "/dev/null"])
        b.case(4, f"{sub} broken link named", [sub, os.path.join(w, "broken.jpg")])

    # Class 5: silent wrong answers.
    half = b.path("half.jpg", frame[: len(frame) // 2])
    for sub in image_subs:
        b.case(5, f"{sub} JPEG cut in half", [sub, half])
    full_png = open(os.path.join(ROOT, "docs/img/road.png"), "rb").read() if os.path.exists(os.path.join(ROOT, "docs/img/road.png")) else png(320, 240)
    b.case(5, "gist PNG cut in half", ["gist", b.path("half.png", full_png[: len(full_png) // 2])])
    b.case(5, "gist PPM cut in half", ["gist", b.path("half.ppm", ppm(320, 240)[: 320 * 240 * 3 // 2])])
    uniform = b.path("uniform.png", png(320, 240, (128, 128, 128)))
    def no_confident_road(code, out, err):
        import json
        for line in out.splitlines():
            r = json.loads(line)
            if r.get("vp") is not None:
                return f"VP {r['vp']} on a uniform frame"
            c = r.get("center_x")
            if c is not None and not (0 <= c <= r["width"]):
                return f"road center {c} outside the image"
        return None
    for m in ("hough", "gabor", "region", "fused"):
        b.case(5, f"road --method {m} uniform frame", ["road", "--method", m, uniform], expect="ok", check=no_confident_road)
    b.case(5, "pipeline uniform frame", ["pipeline", uniform], expect="ok", check=no_confident_road)
    os.makedirs(os.path.join(tmp, "seq"), exist_ok=True)
    with open(os.path.join(tmp, "seq/a.jpg"), "wb") as f:
        f.write(frame)
    with open(os.path.join(tmp, "seq/b.png"), "wb") as f:
        f.write(png(640, 240))
    b.case(5, "pipeline frames of two sizes", ["pipeline", os.path.join(tmp, "seq")], expect="ok")
    b.case(5, "road --sequence frames of two sizes", ["road", "--sequence", "--method", "fused", os.path.join(tmp, "seq")], expect="ok")
    for v in ("2", "-1", "0", "NaN", "inf"):
        b.case(5, f"match --ratio {v}", ["match", f"--ratio={v}", FRAME, FRAME2])
    b.case(5, "gist --out /dev/full", ["gist", "--out", "/dev/full", FRAME, FRAME2, FRAME, FRAME2],
           check=lambda c, o, e: "counted as input failure" if "input(s) failed" in e else None)
    b.case(5, "pipeline --overlay onto a file", ["pipeline", "--overlay", FRAME, FRAME])
    b.case(5, "decode nmea --out /dev/full", ["decode", "nmea", "--out", "/dev/full", NMEA])
    noversion = b.path("nov.scen", b"0\tarena.map\t49\t49\t1\t1\t2\t2\t1\n0\tarena.map\t49\t49\t1\t1\t60\t2\t1\n")
    b.case(5, "plan scen without version, bad line 2", ["plan", "--map", MAP, "--scen", noversion],
           check=lambda c, o, e: None if "line 2" in e else "wrong line number: " + e.strip()[:80])
    blocked = b.path("blocked.map", b"type octile\nheight 3\nwidth 4\nmap\n.@..\n.@..\n.@..\n")
    bscen = b.path("blocked.scen", b"version 1\n0\tb.map\t4\t3\t1\t0\t0\t2\t0\n0\tb.map\t4\t3\t0\t0\t1\t1\t0\n")
    b.case(5, "plan start / goal blocked", ["plan", "--map", blocked, "--scen", bscen], expect="ok",
           check=lambda c, o, e: None if o.count("blocked") == 2 else "reason dropped: " + o[:120])

    sys.exit(1 if b.report() else 0)


if __name__ == "__main__":
    main()
