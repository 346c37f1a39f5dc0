import numpy as np
import pytest

from drill_env.calibration.record import load_record, shipped_record_path


@pytest.fixture(scope="session")
def shipped():
    """The shipped lab-rig record (Real et al. 2018), SI units."""
    return load_record(shipped_record_path())


@pytest.fixture(scope="session")
def excerpt(shipped, tmp_path_factory):
    """The first 8 s of the shipped record as a CSV file."""
    path = tmp_path_factory.mktemp("data") / "excerpt.csv"
    shipped.window(0.0, 8.0).to_csv(path)
    return path


def write_csv(path, columns: dict[str, np.ndarray]) -> None:
    names = list(columns)
    rows = np.column_stack([columns[n] for n in names])
    np.savetxt(path, rows, delimiter=",", header=",".join(names), comments="", fmt="%.9g")


@pytest.fixture(scope="session")
def shipped_long():
    """The shipped 36 s record (Real et al. 2018), cleaned as calibrate and validate clean it."""
    from drill_env.calibration.fit_data import prepare

    return prepare(load_record(shipped_record_path("long"))).record
