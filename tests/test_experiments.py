"""The reference tables: found wherever the repository is cloned, and the packaged copies equal
to the project's shared data (so they cannot drift from the cited source)."""
import pytest

from compare import experiments as ex


@pytest.mark.parametrize("name", [ex.FRONT_FILE, ex.HEIGHT_FILE])
def test_packaged_tables_equal_the_shared_data(name):
    shared = ex.shared_data_dir()
    if shared is None:
        pytest.skip("no shared/data beside this clone: nothing to compare the packaged copy with")
    assert (ex.PACKAGED / name).read_bytes() == (shared / name).read_bytes()


def test_tables_load_from_the_packaged_copies_alone(monkeypatch):
    # a clone with no shared/data beside it (a new user's folder) still has Martin & Moyce
    monkeypatch.setattr(ex, "shared_data_dir", lambda: None)
    assert ex.data_dir() == ex.PACKAGED
    cols, table, header = ex.read_csv(ex.FRONT_FILE)
    assert table.shape[0] == 15 and any("Martin" in h for h in header)
