"""The experiment spec: a strict pydantic schema, a YAML loader that refuses ambiguity, and `--set` overrides.

`schema` holds the sections, `loading` reads files and applies overrides, `reference` documents every key.

May import: motion, and dgrasp's shared modules (names of methods come from dgrasp.registry).
"""

from dgrasp.spec.loading import (
    apply_override,
    check_optional_extras,
    load_spec,
    read_spec_file,
    sections_json,
    spec_to_yaml,
    validate_spec,
    with_overrides,
)
from dgrasp.spec.path_section import PATH_MODELS, CircularPathSpec, LinearPathSpec, PathSpec, SinusoidalPathSpec
from dgrasp.spec.reference import reference, reference_markdown
from dgrasp.spec.schema import ExperimentSpec
from dgrasp.spec.types import SpecError
from dgrasp.spec.yamlio import parse_yaml

__all__ = [
    "PATH_MODELS",
    "CircularPathSpec",
    "ExperimentSpec",
    "LinearPathSpec",
    "PathSpec",
    "SinusoidalPathSpec",
    "SpecError",
    "apply_override",
    "check_optional_extras",
    "load_spec",
    "parse_yaml",
    "read_spec_file",
    "reference",
    "reference_markdown",
    "sections_json",
    "spec_to_yaml",
    "validate_spec",
    "with_overrides",
]
