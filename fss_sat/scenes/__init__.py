"""Perception from pixels: rendered scenes of states and a zero-shot image estimator.

- `layout`: `SceneLayout`, the visual role of each predicate and the colour of each object
  (`layout_for`: built in for tables, realrobot, blocksworld; a spec for any other domain);
- `render`: `render_state` / `render_states` (numpy, deterministic per seed), `CameraEffects`
  (`CLEAN`, `CAMERA`), `write_pngs`;
- `estimator`: `ImageEstimator`, per-atom probabilities from colour segmentation and geometry;
- `s3e_backend`: `SceneVLM`, an s3e `VLMBackend` answering s3e's queries from the image.
"""

from __future__ import annotations

from fss_sat.scenes.estimator import ImageEstimator
from fss_sat.scenes.layout import SceneLayout, layout_for, layout_from_spec
from fss_sat.scenes.render import CAMERA, CLEAN, CameraEffects, render_state, render_states, save_png, write_pngs

__all__ = [
    "CAMERA",
    "CLEAN",
    "CameraEffects",
    "ImageEstimator",
    "SceneLayout",
    "layout_for",
    "layout_from_spec",
    "render_state",
    "render_states",
    "save_png",
    "write_pngs",
]
