"""numba's cache follows every kernel source file, not only the one defining a function."""

from __future__ import annotations

import importlib.util
import sys

from world.kernel import cache as kernel_cache
from world.kernel import step

MODULE = '''
import numba as nb


@nb.njit(cache=True)
def twice(x):
    return 2 * x
'''


def _load(tmp_path, name="cached_twice"):
    path = tmp_path / f"{name}.py"
    path.write_text(MODULE)
    spec = importlib.util.spec_from_file_location(name, path)
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module
    spec.loader.exec_module(module)
    return module


def test_a_changed_source_digest_empties_the_cache_once(tmp_path):
    mod = _load(tmp_path)
    assert mod.twice(3) == 6  # compiled and saved on disk
    assert mod.twice._cache._cache_file._load_index()
    assert kernel_cache.drop_stale([mod], mod.twice)  # no stamp yet: dropped
    assert not mod.twice._cache._cache_file._load_index()
    stamp = tmp_path / "__pycache__" / kernel_cache.stamp_name(mod.twice)
    assert stamp.read_text().strip() == kernel_cache.sources_digest()
    assert not kernel_cache.drop_stale([mod], mod.twice)  # the same sources: kept
    stamp.write_text("an older kernel_parts.py\n")
    assert kernel_cache.drop_stale([mod], mod.twice)


def test_the_digest_covers_every_kernel_file_and_the_kernels_stamp_is_current():
    names = {p.name for p in kernel_cache.SOURCES}
    assert {"step.py", "wide.py", "laws.py", "motion.py", "geometry.py", "sight.py"} <= names
    for anchor in (step.fused_step,):
        folder = anchor._cache.cache_path
        assert (folder and open(f"{folder}/{kernel_cache.stamp_name(anchor)}").read().strip()
                == kernel_cache.sources_digest())
