"""Harmless payloads for the agent-loading tests: a pickle that, when unpickled, writes a file.

``poisoned(src, dst, sentinel, where)`` copies an agent folder and plants the payload in it:
``"data"`` as a ``":serialized:"`` entry of the model zip's data (what stable-baselines3's
``load`` unpickles), ``"weights"`` as the zip's ``policy.pth``, ``"kwargs"`` as its
``policy_kwargs``, ``"pickle"`` as a ``vecnormalize.pkl`` beside it.
"""

import base64
import json
import pickle
import shutil
import zipfile
from pathlib import Path


class _Payload:
    def __init__(self, sentinel: Path) -> None:
        self.code = f"open({str(sentinel)!r}, 'w').write('the payload ran')"

    def __reduce__(self):
        return (exec, (self.code,))


def payload(sentinel: Path) -> bytes:
    return pickle.dumps(_Payload(sentinel))


def _rewrite_zip(path: Path, replace: dict[str, bytes]) -> None:
    with zipfile.ZipFile(path) as z:
        members = {n: z.read(n) for n in z.namelist()}
    members |= replace
    with zipfile.ZipFile(path, "w") as z:
        for n, b in members.items():
            z.writestr(n, b)


def poisoned(src: Path, dst: Path, sentinel: Path, where: str) -> Path:
    shutil.copytree(src, dst)
    model = dst / ("best_model.zip" if (dst / "best_model.zip").exists() else "model.zip")
    blob = payload(sentinel)
    for m in {model, dst / "model.zip"} if (dst / "model.zip").exists() else {model}:
        with zipfile.ZipFile(m) as z:
            data = json.loads(z.read("data"))
        ser = {":type:": "<class 'numpy.ndarray'>", ":serialized:": base64.b64encode(blob).decode()}
        if where == "data":
            data["_last_obs"] = ser
            _rewrite_zip(m, {"data": json.dumps(data).encode()})
        elif where == "kwargs":
            data["policy_kwargs"] = ser
            _rewrite_zip(m, {"data": json.dumps(data).encode()})
        elif where == "weights":
            _rewrite_zip(m, {"policy.pth": blob})
    if where == "pickle":
        (dst / "vecnormalize.pkl").write_bytes(blob)
    return dst
