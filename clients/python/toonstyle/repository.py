"""Reading a trained model's factor matrices straight from the model
repository directory (core/store/README.md): ``<root>/<model>/<version>/``
holds ``meta.json`` and one ``.npy`` per matrix (float64, C order, 2-D),
where ``<root>`` is the model service's ``<data_dir>/models``.

Loading checks each file's SHA-256 against meta.json, as the service does,
so a half-copied or corrupt version raises instead of returning garbage.
"""

import hashlib
import json
import os
from dataclasses import dataclass

import numpy as np


class RepositoryError(Exception):
    """A version is missing, incomplete or fails its checksums."""


@dataclass
class ModelFiles:
    name: str
    version: int
    path: str
    meta: dict
    arrays: dict  # "U", "W", "P", "V_000", ... -> np.ndarray

    @property
    def characters(self):
        return list(self.meta.get("characters", []))

    def __getitem__(self, key):
        return self.arrays[key]

    def style_weights(self, character):
        """V_c, the style weights of one character (``V_000``.. in the
        order of meta.json's ``characters``)."""
        try:
            index = self.characters.index(character)
        except ValueError:
            raise KeyError(f"model {self.name} v{self.version} has no character "
                           f"{character!r} (has {self.characters})") from None
        return self.arrays[f"V_{index:03d}"]


def _versions(model_dir):
    return sorted(int(d) for d in os.listdir(model_dir) if d.isdigit())


def load_model_files(root, model, version=0, verify=True):
    """Loads ``<root>/<model>/<version>`` (version 0 = the newest); raises
    RepositoryError when the version is absent or a file fails its check."""
    model_dir = os.path.join(root, model)
    if not os.path.isdir(model_dir):
        raise RepositoryError(f"no model {model!r} under {root}")
    if version == 0:
        found = _versions(model_dir)
        if not found:
            raise RepositoryError(f"model {model!r} has no version under {model_dir}")
        version = found[-1]
    path = os.path.join(model_dir, str(version))
    try:
        with open(os.path.join(path, "meta.json"), encoding="utf-8") as f:
            meta = json.load(f)
    except (OSError, ValueError) as e:
        raise RepositoryError(f"{path}/meta.json: {e}") from e
    arrays = {}
    for file_name, info in meta.get("files", {}).items():
        file_path = os.path.join(path, file_name)
        try:
            with open(file_path, "rb") as f:
                data = f.read()
        except OSError as e:
            raise RepositoryError(f"{file_path}: {e}") from e
        if verify and hashlib.sha256(data).hexdigest() != info.get("sha256"):
            raise RepositoryError(f"{file_path}: SHA-256 does not match meta.json")
        with open(file_path, "rb") as f:
            array = np.load(f, allow_pickle=False)
        if verify and list(array.shape) != list(info.get("shape", array.shape)):
            raise RepositoryError(f"{file_path}: shape {array.shape} is not meta.json's "
                                  f"{info.get('shape')}")
        arrays[os.path.splitext(file_name)[0]] = array
    return ModelFiles(name=model, version=version, path=path, meta=meta, arrays=arrays)
