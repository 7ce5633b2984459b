"""The shared end of every command's output: what was written where (issue 17).

Reference: the files created in the test (names, byte counts) and the format documented in
:func:`rotorlab.cli.common.echo_written`.
"""

from rotorlab.cli.common import written_lines


def test_lists_each_file_with_size_and_what_it_is(tmp_path):
    (tmp_path / "report.html").write_text("x" * 2500)
    (tmp_path / "summary.json").write_text("{}")
    (tmp_path / "store").mkdir()
    (tmp_path / "store" / "a.nc").write_bytes(b"1234")
    (tmp_path / ".hidden").write_text("no")
    lines = written_lines(tmp_path)
    assert lines[0] == f"written to {tmp_path}/:"
    body = {line.split()[0]: line for line in lines[1:]}
    assert set(body) == {"report.html", "summary.json", "store/"}
    assert "2.5 kB" in body["report.html"] and "browser" in body["report.html"]
    assert "2 B" in body["summary.json"] and "rotorlab version" in body["summary.json"]
    assert "4 B" in body["store/"] and "1 files" in body["store/"] and "resum" in body["store/"]
    assert all(line.startswith("  ") for line in lines[1:])


def test_given_paths_keep_their_order_and_missing_ones_are_skipped(tmp_path):
    (tmp_path / "b.nc").write_bytes(b"0" * 10)
    (tmp_path / "a.png").write_bytes(b"0")
    elsewhere = tmp_path.parent / f"{tmp_path.name}-validation.md"
    elsewhere.write_text("# v")
    lines = written_lines(tmp_path, [tmp_path / "b.nc", tmp_path / "gone.txt",
                                     tmp_path / "a.png", elsewhere])
    names = [line.split()[0] for line in lines[1:]]
    assert names == ["b.nc", "a.png", str(elsewhere)]
    assert "netCDF" in lines[1] and "PNG" in lines[2]


def test_nothing_written():
    assert written_lines(None) == ["written: nothing (give --out DIR to keep the results)"]
