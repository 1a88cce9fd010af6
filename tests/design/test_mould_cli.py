"""`softgrip design mould` through the real console entry point (subprocess): files, sheet, one-line errors."""
import subprocess
import sys

from softgrip.design.mould.export import read_stl
from softgrip.design.mould.shapes import topology

PARTS = ("body_mould", "core_lid", "port_pin", "tray")


def sg(*args):
    return subprocess.run([sys.executable, "-m", "softgrip", "design", "mould", *args], capture_output=True, text=True)


def test_final_design_writes_every_part_preview_and_sheet(tmp_path):
    out = tmp_path / "mould"
    r = sg("--out", str(out), "--density", "1.08g/cm3")
    assert r.returncode == 0, r.stderr
    names = {p.name for p in out.iterdir()}
    assert names == {f"{p}.{e}" for p in PARTS for e in ("stl", "3mf")} | {"preview.png", "section.png", "casting.md"}
    for png in ("preview.png", "section.png"):
        assert (out / png).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    for p in PARTS:
        assert topology(*read_stl((out / f"{p}.stl").read_bytes())).solid
    sheet = (out / "casting.md").read_text()
    assert "1.080 g/cm^3 (given)" in sheet and "| finger | 25.10 | 27.1 |" in sheet
    assert "silicone 25.10 cm^3" in r.stdout


def test_design_flags_change_the_mould(tmp_path):
    r = sg("--base", "initial", "--x", "11", "--n", "10", "--no-preview", "--out", str(tmp_path))
    assert r.returncode == 0, r.stderr
    assert "mould for L 129 mm, 10 airbags" in r.stdout
    assert "estimate" in (tmp_path / "casting.md").read_text()
    assert not (tmp_path / "preview.png").exists()


def test_bad_input_is_one_line_and_writes_nothing(tmp_path):
    out = tmp_path / "never"
    for args, words in ((["--a", "12"], "must be smaller than the pitch"),
                        (["--b", "21"], "must be smaller than the width"),
                        (["--groove", "0.3", "--x", "9.3"], "narrower than the nozzle"),
                        (["--min-wall", "3.5mm"], "thinner than the minimum wall"),
                        (["--tube-od", "19mm"], "tube socket"),
                        (["--density", "heavy"], "cannot read density"),
                        (["--base", "huge"], "unknown base design")):
        r = sg(*args, "--out", str(out))
        assert r.returncode != 0 and words in r.stderr, (args, r.stderr)
        assert len(r.stderr.strip().splitlines()) == 1, r.stderr
        assert not out.exists()
    blocker = tmp_path / "file"
    blocker.write_text("x")
    r = sg("--out", str(blocker))
    assert r.returncode != 0 and "is a file" in r.stderr
