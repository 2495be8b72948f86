import pytest

from quadlab.util.prose import ProseMismatch, building_book, check_prose


def test_holding_sentence_passes_everywhere(monkeypatch):
    for value in ("1", "0", ""):
        monkeypatch.setenv("QUADLAB_BOOK_BUILD", value)
        assert check_prose(True, "the gallop is faster") is None


def test_book_build_raises_naming_the_sentence(monkeypatch):
    monkeypatch.setenv("QUADLAB_BOOK_BUILD", "1")
    assert building_book()
    with pytest.raises(ProseMismatch, match="the gallop is faster.*2 of 3 runs"):
        check_prose(False, "the gallop is faster", found="2 of 3 runs")


def test_outside_the_build_prints_a_note(monkeypatch, capsys):
    monkeypatch.delenv("QUADLAB_BOOK_BUILD", raising=False)
    assert not building_book()
    assert check_prose(False, "the gallop is faster", found="2 of 3 runs") is None
    out = capsys.readouterr().out
    assert out.startswith("Note: the text says 'the gallop is faster'") and "2 of 3 runs" in out
