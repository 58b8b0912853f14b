"""Datasets of many walks (issue 14): ``freewalk dataset`` draws each clip's parameters from a
SPEC (:mod:`.spec`), computes the clips on Dask and writes them as Parquet shards
(:mod:`.shards`, :mod:`.generate`); :func:`load` reads them back (:mod:`.store`).
See docs/datasets.md."""

from freewalk.datasets.generate import build
from freewalk.datasets.shards import DatasetConfig, RadarOptions
from freewalk.datasets.spec import PARAMETERS, Spec, parse_spec
from freewalk.datasets.store import Clip, Dataset, load

__all__ = ["PARAMETERS", "Clip", "Dataset", "DatasetConfig", "RadarOptions", "Spec", "build",
           "load", "parse_spec"]
