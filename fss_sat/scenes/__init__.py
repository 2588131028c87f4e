"""Perception from pixels: rendered scenes of states and a zero-shot image estimator.

- `layout`: `SceneLayout`, the visual role of each predicate and the colour of each object
  (`layout_for`: built in for every shipped domain; a spec, or a JSON spec file read by
  `read_spec`, for any other domain);
- `scene`: where the boxes of a state go (`canvas_size`, `scene_boxes`);
- `render`: `render_state` / `render_states` (numpy, deterministic per seed), `CameraEffects`
  (`CLEAN`, `CAMERA`, `HARD`), `write_pngs`; `effects`: what `HARD` adds;
- `estimator`: `ImageEstimator`, per-atom probabilities from colour segmentation and geometry;
- `learned`: `LearnedImageEstimator`, a small torch CNN trained on renderings (torch loads on first use);
- `s3e_backend`: `SceneVLM`, an s3e `VLMBackend` answering s3e's queries from the image.
"""

from __future__ import annotations

from fss_sat.scenes.estimator import ImageEstimator
from fss_sat.scenes.layout import SceneLayout, layout_for, layout_from_spec, read_spec
from fss_sat.scenes.learned import LearnedImageEstimator
from fss_sat.scenes.render import CAMERA, CLEAN, HARD, CameraEffects, render_state, render_states, save_png, write_pngs

__all__ = [
    "CAMERA",
    "CLEAN",
    "HARD",
    "CameraEffects",
    "ImageEstimator",
    "LearnedImageEstimator",
    "SceneLayout",
    "layout_for",
    "layout_from_spec",
    "read_spec",
    "render_state",
    "render_states",
    "save_png",
    "write_pngs",
]
