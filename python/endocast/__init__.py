"""endocast from Python: CT colonography volumes, the phantom and its ground truth, the CPU
cleansing renderer and the centreline (docs/python.md).

Frames and axes: world points are LPS millimetres; ``Volume.array`` is (z, y, x), the order
SimpleITK's ``GetArrayFromImage`` gives, over the volume's own memory (no copy); ``spacing``,
``origin`` and ``index_to_world`` take and give (x, y, z). Errors are ``endocast.Error``
carrying endocast's message. The GIL is released while the C++ core reads, renders or
generates, so threads of Python run meanwhile.
"""

import json as _json

from ._endocast import (Error, Phantom, Renderer, Volume, cleanse, from_array, intensity_check, read, render, tagging, wall_mesh,
                        write, write_mesh, write_png)
from ._endocast import has_gpu_path

if has_gpu_path:
    from ._endocast import GpuRenderer

__all__ = ["Error", "GpuRenderer", "Phantom", "Renderer", "Volume", "has_gpu_path", "centreline", "cleanse", "coverage", "from_array", "ground_truth", "intensity_check",
           "phantom", "polyp_candidates", "read", "render", "tagging", "wall_mesh", "write",
           "write_mesh", "write_png"]


def phantom(preset="paper", threads=0, **params):
    """The phantom preset's CT volume and its ground truth: ``(volume, truth, phantom)``.

    ``truth`` is the dict of ``endocast phantom --truth`` (polyps, camera poses, fluid level,
    gravity; docs/phantom.md); ``phantom`` answers point queries (``material``,
    ``signed_distance_to_mucosa``). ``params``: ``size`` (x, y, z voxels), ``spacing`` (mm),
    ``seed``, as ``Phantom`` takes them.
    """
    ph = Phantom(preset, **params)
    return ph.generate(threads), ground_truth(ph), ph


def ground_truth(ph):
    """The phantom's ground truth as a dict (the JSON `endocast phantom` writes beside the volume)."""
    return _json.loads(ph._ground_truth_json())


def centreline(volume, threads=0):
    """The lumen's centreline per segment, as the dict of ``endocast centreline`` (LPS mm)."""
    return _json.loads(_endocast_centreline(volume, threads))


def polyp_candidates(volume, gravity=None, threshold=None, all=False, threads=0, progress=None):
    """Polyp candidates on the cleansed wall, as the dict of ``endocast polyps`` (LPS mm, sorted by score)."""
    from ._endocast import _polyp_candidates_json

    kwargs = {} if threshold is None else {"threshold": threshold}
    return _json.loads(_polyp_candidates_json(volume, gravity=gravity, all=all, threads=threads, progress=progress, **kwargs))


def coverage(volume, gravity=None, step_mm=2.5, size=96, visits=True, threads=0, progress=None):
    """What fly-throughs along the centreline see of the wall, both ways and after visiting the
    unseen patches: the dict of ``endocast coverage`` (docs/coverage.md)."""
    from ._endocast import _coverage_json

    return _json.loads(_coverage_json(volume, gravity=gravity, step_mm=step_mm, size=size, visits=visits, threads=threads,
                                      progress=progress))


def _endocast_centreline(volume, threads):
    from ._endocast import _centreline_json

    return _centreline_json(volume, threads)
