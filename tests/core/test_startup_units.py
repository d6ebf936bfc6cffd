"""pint's registry from cosim's cache folder: the same conversions as a freshly parsed one, and
a damaged or unusable cache falls back to parsing."""

import pytest

from startup_helpers import python

CHECK = ("from cosim.core.units import to_si, cache_folder\n"
         "print(cache_folder(), to_si('120 mmHg', 'Pa'), to_si('4e5 dyn/cm^3', 'Pa/m'), "
         "to_si('5 cm', 'm'))")


def _values(env) -> tuple[str, list[float]]:
    folder, *values = python(CHECK, env=env).stdout.split()
    return folder, [float(v) for v in values]


def test_the_cached_registry_converts_like_a_parsed_one(tmp_path):
    env = {"XDG_CACHE_HOME": str(tmp_path)}
    folder, first = _values(env)                      # parses and fills the cache
    cached = list((tmp_path / "cosim" / "pint").iterdir())
    assert folder == str(tmp_path / "cosim" / "pint") and cached
    assert _values(env)[1] == first                   # from the cache
    # 1 dyn/cm^3 = 1e-5 N / 1e-6 m^3 = 10 Pa/m
    assert first == pytest.approx([120 * 133.322387415, 4e6, 0.05], rel=1e-12)


def test_a_damaged_or_unusable_cache_falls_back_to_parsing(tmp_path):
    env = {"XDG_CACHE_HOME": str(tmp_path)}
    _, first = _values(env)
    for f in (tmp_path / "cosim" / "pint").iterdir():
        f.write_text("garbage")
    assert _values(env)[1] == first
    blocked = tmp_path / "a_file"
    blocked.write_text("not a folder")
    assert _values({"XDG_CACHE_HOME": str(blocked)})[1] == first
