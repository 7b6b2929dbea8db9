"""The tutorials' notebook helpers: the inline replay and the exercise checks."""

import html

import pytest

from drake_push.viz.notebook import check, replay_iframe, show_replay


def test_replay_iframe_inlines_the_page(tmp_path):
    page = tmp_path / "r.html"
    page.write_text('<html><body><script>var a = "x" & 1;</script></body></html>')
    frame = replay_iframe(page, height=300)
    assert "<iframe srcdoc=" in frame and "height:300px" in frame
    srcdoc = frame.split('srcdoc="', 1)[1].split('" style=', 1)[0]
    assert '"' not in srcdoc and html.unescape(srcdoc) == page.read_text()


def test_show_replay_is_an_html_display(tmp_path):
    pytest.importorskip("IPython")
    page = tmp_path / "r.html"
    page.write_text("<html><body>hi</body></html>")
    assert "<iframe" in show_replay(page)._repr_html_()


def test_check(capsys):
    assert not check(None, 1.0)
    assert "not answered" in capsys.readouterr().out
    assert check(0.0333, 0.0333, tol=1e-3)
    assert not check(0.05, 0.0333, tol=1e-3, hint="uniform pressure")
    assert "uniform pressure" in capsys.readouterr().out
    assert not check(True, 1.0)  # a bool is not a number
    assert check(["b", "a"], {"a", "b"}) and not check(["a"], {"a", "b"})
    assert check("mpf", "mpf") and not check("pf", "mpf")
    assert check(False, False) and not check(True, False)
