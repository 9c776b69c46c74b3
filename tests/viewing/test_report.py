"""``rhex report``: one self-contained HTML page of an output folder (a run's, or an experiment's JSON and PNGs)."""

import base64
import re
import shutil

from rhex.viewing import report

URL = re.compile(r"""\b(?:src|href|poster|data)\s*=\s*["']([^"']*)["']""", re.IGNORECASE)


def self_contained(page: str) -> None:
    """Every address in ``page`` is a data URI, and no external one is named anywhere."""
    assert [u for u in URL.findall(page) if not u.startswith("data:")] == []
    assert not re.search(r"(?:https?|file|ftp)://|url\(", page, re.IGNORECASE)


def test_the_report_of_a_pronk_holds_its_summary_beside_the_thesis_its_figures_and_its_video(pronk_report,
                                                                                             pronk_folder):
    page = pronk_report.read_text()
    self_contained(page)
    assert "Beside the thesis" in page and "Table 6" in page and "Table 8" in page and "Fig. 41" in page
    assert "<td>mean speed</td>" in page and "speed_mps" in page          # ours beside the thesis's; the summary
    assert page.count("<video") == 1
    embedded = re.search(r'<video [^>]*src="data:video/mp4;base64,([^"]+)"', page).group(1)
    assert base64.b64decode(embedded) == (pronk_folder / "video.mp4").read_bytes()
    for figure in ("contact_diagram.png", "leg1_trajectory.png", "electrical.png", "vertical_orbit.png",
                   "horizontal_motion.png"):
        assert f"<figcaption>{figure}</figcaption>" in page
    assert page.count('src="data:image/png;base64,') == 5
    assert "Settings (SI units)" in page and "touchdown.high_current" in page and "leg.compliance_angle" in page
    assert "report.html" in (pronk_folder / ".rhex-outputs.json").read_text()


def test_a_folder_of_a_json_result_and_figures_is_reported_as_tables(run, tmp_path):
    out = tmp_path / "return-map"
    assert run("return-map", "--damping", "2.71", "--forward-speed", "1", "--out", out)[0] == 0
    status, stdout, err = run("report", out, "--out", tmp_path / "page.html")
    assert status == 0, err
    page = (tmp_path / "page.html").read_text()
    self_contained(page)
    assert "return_map.json: the result" in page and "<figcaption>restitution.png</figcaption>" in page
    assert "<video" not in page and not (out / "report.html").exists()
    drops = tmp_path / "drop-test"
    assert run("drop-test", "--drops", "2", "--out", drops)[0] == 0
    assert run("report", drops)[0] == 0
    page = (drops / "report.html").read_text()
    assert "Table 8" in page and "stance time, mean" in page and "drops" in page


def test_bad_input_is_refused_and_nothing_is_written(refused, tmp_path):
    refused(["report", tmp_path / "missing"], ["RUN_DIR", "does not exist"])
    (tmp_path / "empty").mkdir()
    refused(["report", tmp_path / "empty"], ["nothing to report"], out=tmp_path / "empty" / "report.html")
    refused(["report", tmp_path / "empty", "--out", tmp_path / "page.txt"], [".html"], out=tmp_path / "page.txt")


def test_a_video_over_the_limit_is_referenced_beside_the_page(pronk_folder, run, tmp_path, monkeypatch):
    monkeypatch.setattr(report, "EMBED_LIMIT", 1000)
    page_file = tmp_path / "elsewhere" / "page.html"
    assert run("report", pronk_folder, "--out", page_file)[0] == 0
    page = page_file.read_text()
    src = re.search(r'<video [^>]*src="([^"]+)"', page).group(1)
    assert (page_file.parent / src).resolve() == (pronk_folder / "video.mp4").resolve()
    assert "over the 0 MB this page embeds: it plays from" in page


def test_no_video_leaves_a_run_without_one(short_pronk, run, tmp_path):
    folder = tmp_path / "run"
    shutil.copytree(short_pronk("sagittal"), folder, ignore=shutil.ignore_patterns("*.mp4", "*.html"))
    status, stdout, err = run("report", folder, "--no-video")
    assert status == 0, err
    page = (folder / "report.html").read_text()
    assert "<video" not in page and "No video: render one with" in page and not (folder / "video.mp4").exists()
    assert "no summary" in page and "<figcaption>contact_diagram.png</figcaption>" in page
