"""The type stubs cover the native module: every public class, method, property and function
of `phorce._native` has a stub in `phorce/_native.pyi`, and every name the package exports is
in `phorce/__init__.pyi`."""

from __future__ import annotations

import ast
from pathlib import Path

import phorce
import phorce._native as native

PKG = Path(phorce.__file__).parent


def stubbed(path: Path) -> dict[str, set[str]]:
    out: dict[str, set[str]] = {}
    for node in ast.parse(path.read_text()).body:
        if isinstance(node, ast.ClassDef):
            out[node.name] = {b.name for b in node.body if isinstance(b, ast.FunctionDef)} | {
                b.target.id for b in node.body if isinstance(b, ast.AnnAssign) and isinstance(b.target, ast.Name)
            }
        elif isinstance(node, ast.FunctionDef):
            out[node.name] = set()
        elif isinstance(node, ast.AnnAssign) and isinstance(node.target, ast.Name):
            out[node.target.id] = set()
        elif isinstance(node, ast.ImportFrom):
            for a in node.names:
                out[a.asname or a.name] = set()
    return out


def test_native_stubs_are_complete():
    stubs = stubbed(PKG / "_native.pyi")
    for name in dir(native):
        if name.startswith("_") and name != "__version__":
            continue
        obj = getattr(native, name)
        if isinstance(obj, type):
            public = {a for a in dir(obj) if not a.startswith("_")}
            assert public <= stubs[name], (name, public - stubs[name])
            assert obj.__doc__, name
        elif callable(obj):
            assert name in stubs, name
            assert obj.__doc__, name


def test_package_stubs_are_complete():
    stubs = stubbed(PKG / "__init__.pyi")
    for name in phorce.__all__:
        assert name in stubs, name
