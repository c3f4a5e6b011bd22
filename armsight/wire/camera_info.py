"""``sensor_msgs/msg/CameraInfo`` to and from the core's camera model
(:class:`armsight.geometry.camera_model.CameraModel`).

A camera publishes one model for many frames: the message's arrays are built once per model and shared,
read-only, by every message made from it, and the model read back from a message is kept for the same values,
so that neither side pays for the conversion per frame.
"""

from __future__ import annotations

import threading

import numpy as np

from armsight.geometry.camera_model import CameraModel
from armsight.wire.msgs.sensor_msgs import CameraInfo
from armsight.wire.msgs.std_msgs import Header

_KEEP = 8  # models remembered each way (a run has one camera, rarely two sizes)
_arrays: dict[int, tuple[CameraModel, tuple[np.ndarray, ...]]] = {}
_models: dict[tuple, CameraModel] = {}
_lock = threading.Lock()  # a network transport's threads read messages too


def _read_only(a: np.ndarray) -> np.ndarray:
    a.setflags(write=False)
    return a


def _model_arrays(model: CameraModel) -> tuple[np.ndarray, ...]:
    kept = _arrays.get(id(model))
    if kept is not None and kept[0] is model:
        return kept[1]
    with _lock:
        return _remember_arrays(model)


def _remember_arrays(model: CameraModel) -> tuple[np.ndarray, ...]:
    k = np.asarray(model.K, dtype=np.float64)
    p = np.zeros((3, 4))
    p[:, :3] = k
    arrays = (_read_only(np.array(model.D, dtype=np.float64).reshape(-1)), _read_only(k.reshape(-1).copy()),
              _read_only(np.eye(3).reshape(-1)), _read_only(p.reshape(-1)))
    if len(_arrays) >= _KEEP:
        _arrays.pop(next(iter(_arrays)))
    _arrays[id(model)] = (model, arrays)  # the model is kept with its id, so the id cannot be reused
    return arrays


def camera_info(model: CameraModel, header: Header) -> CameraInfo:
    """The CameraInfo of ``model`` (K, D; R the identity, P = [K | 0]: an unrectified camera)."""
    d, k, r, p = _model_arrays(model)
    return CameraInfo(header, int(model.height), int(model.width), model.distortion_model, d, k, r, p)


def camera_model(info: CameraInfo) -> CameraModel:
    """The camera model of a CameraInfo (K, D, the size and the header's frame)."""
    k = np.asarray(info.k, dtype=np.float64)
    d = np.asarray(info.d, dtype=np.float64)
    key = (k.tobytes(), d.tobytes(), int(info.width), int(info.height), info.header.frame_id)
    model = _models.get(key)
    if model is not None:
        return model
    with _lock:
        model = CameraModel(K=k.reshape(3, 3), D=d, width=int(info.width), height=int(info.height),
                            frame_id=info.header.frame_id)
        if len(_models) >= _KEEP:
            _models.pop(next(iter(_models)))
        _models[key] = model
        return model
