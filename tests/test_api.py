"""The public API: one import, every name resolves, and importing it costs nothing."""

from __future__ import annotations

import subprocess
import sys

import fictload


def test_all_lists_exactly_the_exports() -> None:
    assert set(fictload.__all__) == {"__version__", *fictload._EXPORTS}
    assert len(fictload.__all__) == len(set(fictload.__all__))


def test_every_public_name_resolves_to_its_module() -> None:
    for name, module in fictload._EXPORTS.items():
        value = getattr(fictload, name)
        assert getattr(value, "__module__", "").startswith(f"fictload.{module}") \
            or module == "exceptions", (name, module)


def test_unknown_name_is_an_attribute_error() -> None:
    try:
        fictload.no_such_name  # noqa: B018
    except AttributeError as exc:
        assert "no_such_name" in str(exc)
    else:  # pragma: no cover
        raise AssertionError("no AttributeError")


def test_import_is_lazy() -> None:
    heavy = "('pinocchio', 'matplotlib', 'scipy')"
    code = f"import sys, fictload; print(sorted(m for m in {heavy} if m in sys.modules))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"
