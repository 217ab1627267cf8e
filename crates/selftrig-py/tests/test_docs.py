"""The package's documentation: every public function, method and class has a numpydoc
docstring with the sections that apply to it (numpydoc's own validation, plus a Raises
section wherever the code raises or calls the native module), and every Examples section
runs as a doctest."""

import dataclasses
import doctest
import importlib
import inspect

import pytest

import selftrig

numpydoc_validate = pytest.importorskip("numpydoc.validate")
from numpydoc.docscrape import ClassDoc, FunctionDoc  # noqa: E402

# numpydoc's checks that are about content: a docstring, the parameters (all, and no others),
# a Returns section for what returns a value, an Examples section.
CHECKS = {"GL08", "PR01", "PR02", "RT01", "EX01"}

MODULES = ["selftrig", "selftrig._scenario", "selftrig._results", "selftrig._documents", "selftrig.sampler", "selftrig.distributed"]


def public_objects():
    """``(dotted name, object)`` of every public function, class, method and property."""
    out = []
    for module, names in ((selftrig, selftrig.__all__), (selftrig.sampler, selftrig.sampler.__all__), (selftrig.distributed, selftrig.distributed.__all__)):
        for name in names:
            obj = getattr(module, name)
            if not (inspect.isclass(obj) or inspect.isfunction(obj)):
                continue
            path = f"{obj.__module__}.{obj.__qualname__}"
            out.append((path, obj))
            if inspect.isclass(obj) and not issubclass(obj, BaseException):
                for attr, member in vars(obj).items():
                    if not attr.startswith("_") and (inspect.isfunction(member) or isinstance(member, (property, classmethod))):
                        out.append((f"{path}.{attr}", getattr(obj, attr) if not isinstance(member, property) else member))
    return out


def test_there_are_public_objects_to_check():
    names = {p for p, _ in public_objects()}
    assert {"selftrig._scenario.Scenario.design_global", "selftrig._results.Results.plot", "selftrig._documents.Document.from_dict"} <= names
    assert len(names) > 60


@pytest.mark.parametrize("path,obj", public_objects(), ids=lambda v: v if isinstance(v, str) else "")
def test_numpydoc_sections(path, obj):
    errors = [(code, msg) for code, msg in numpydoc_validate.validate(path)["errors"] if code in CHECKS]
    if inspect.isclass(obj) and dataclasses.is_dataclass(obj) and issubclass(obj, selftrig.Document):
        # A document's fields are its Attributes (not constructor Parameters): each one named.
        errors = [e for e in errors if e[0] not in ("PR01", "PR02")]
        documented = {n.strip() for a in ClassDoc(obj)["Attributes"] for n in a.name.split(",")}
        missing = [f.name for f in dataclasses.fields(obj) if f.init and f.name not in documented]
        assert not missing, f"{path}: fields not in Attributes: {missing}"
    if inspect.isclass(obj) and issubclass(obj, BaseException):
        # The exceptions (made by the native module) take a message; they document attributes.
        errors = [e for e in errors if e[0] not in ("PR01", "PR02")]
    if isinstance(obj, property):
        errors = [e for e in errors if e[0] != "RT01"]
    assert not errors, f"{path}: {errors}"
    if inspect.isfunction(obj) or inspect.ismethod(obj):
        source = inspect.getsource(obj)
        if "raise " in source or "_selftrig." in source:
            assert FunctionDoc(obj)["Raises"], f"{path}: raises, but has no Raises section"


@pytest.mark.parametrize("name", MODULES)
def test_examples_run(name):
    module = importlib.import_module(name)
    flags = doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE
    result = doctest.testmod(module, optionflags=flags, raise_on_error=False, verbose=False)
    assert result.failed == 0
    if name not in ("selftrig",):
        assert result.attempted > 0
