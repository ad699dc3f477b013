"""Sphinx configuration of the skyreach documentation.

Build (from the repository root, after ``pip install ".[docs]"``)::

    python -m sphinx -W --keep-going -n -b html docs docs/_build/html

Everything the pages show is computed while they build: the tutorials (MyST-Markdown notebooks,
myst-nb) and the example gallery (sphinx-gallery) are executed, the scenario-keys, metrics and
channel tables come from the package (docs/_ext/skyreach_docs.py), and the C++ reference is
Doxygen's XML of cpp/include/skyreach, written into the build directory by that extension and
read by breathe.
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")  # the gallery (in this process) draws off-screen

DOCS = Path(__file__).resolve().parent
ROOT = DOCS.parent
sys.path.insert(0, str(DOCS / "_ext"))
# The package is imported from the source tree when PYTHONPATH says so (a development tree with the
# compiled module copied in), else from the installed wheel.

import skyreach  # noqa: E402

project = "skyreach"
author = "skyreach developers"
copyright = "2026, skyreach developers"
release = skyreach.__version__
version = release

extensions = [
    "myst_nb",  # MyST Markdown pages and MyST-Markdown notebooks (includes myst_parser)
    "sphinx.ext.autodoc",
    "sphinx_gallery.gen_gallery",
    "breathe",
    "skyreach_docs",  # docs/_ext: generated tables, Doxygen run, the public-API check
]

source_suffix = {".rst": "restructuredtext", ".md": "myst-nb"}
exclude_patterns = ["_build", "Thumbs.db", ".DS_Store", "examples/README.txt", "gallery/*.ipynb", "gallery/*.py"]
root_doc = "index"

# --- cross-references: broken ones fail the build (-n -W) ------------------------------------------
nitpicky = True
# No intersphinx: CI reaches PyPI and Debian's mirrors only, so the inventories of docs.python.org,
# numpy, scipy and xarray cannot be fetched, and a mapping to them would fail the build. Names of
# those libraries in signatures therefore cannot resolve; they are ignored here, by library, and
# nothing of skyreach's own is.
nitpick_ignore_regex = [
    # Python's standard library and typing (no inventory without intersphinx)
    (r"py:(class|obj|exc|data)", r"(typing|collections\.abc|os|pathlib|enum|dataclasses|types|argparse)\..*"),
    (r"py:(class|obj|exc|data)", r"(int|float|str|bool|bytes|object|complex|slice|dict|list|tuple|set|type)"),
    (r"py:(class|obj|exc|data)", r"(None|Ellipsis|NoneType|Any|Callable|Sequence|Mapping|Iterator|Iterable)"),
    (r"py:(class|obj|exc|data)", r"(ValueError|KeyboardInterrupt|OSError|TypeError|Exception)"),
    (r"py:(class|obj)", r"(os\.PathLike|PathLike|Path|TextIO|Literal|Self|TypeAlias|SupportsFloat|SupportsIndex)"),
    # numpy, scipy, xarray, dask, python-control, matplotlib: external, no inventory
    (
        r"py:(class|obj|data|func|mod|meth|attr)",
        r"(numpy|np|numpy\.typing|npt|scipy|xarray|xr|dask|distributed|control|matplotlib)(\..*)?",
    ),
    (r"py:(class|obj|data)", r"(NDArray|ArrayLike|DTypeLike|float64|float32|uint8|int64|bool_|Figure|Axes|Dataset)"),
    # pybind11's base class of the compiled classes, and the buffer protocol type of its signatures
    (r"py:(class|obj)", r"(pybind11_builtins\.pybind11_object|typing_extensions\.Buffer)"),
    # Eigen and the C++ standard library in the C++ reference (breathe): external
    (r"cpp:(identifier|type|class|func|member)", r"(Eigen|std)(::.*)?"),
    # Doxygen hands breathe the text of a sizeof(...) template argument as one identifier
    (r"cpp:identifier", r"sizeof\w+"),
    # sim::SimulationResult's arrays are ChannelStorage<kind>::type, a member of a class template's
    # specialisation, and a default member initializer calls DynamicModelReferenceConfig::paper():
    # names Sphinx's C++ domain does not resolve inside a declaration
    (r"cpp:identifier", r"ChannelStorage<ChannelKind::\w+>::type|DynamicModelReferenceConfig::paper"),
    # sim::record_channels is left out of Doxygen's input (its initializer is an X-macro that Doxygen
    # expands into text no C++ parser reads; the channels are the Output guide's checked table), and
    # channel_count's initializer names it
    (r"cpp:identifier", r"record_channels"),
]

# --- MyST --------------------------------------------------------------------------------------------
# No math markup: MathJax would come from a CDN, which neither CI nor a reader offline can reach;
# the equations are written in Unicode, as in the paper's notation (docs/_static/skyreach.css sets them off).
myst_enable_extensions = ["colon_fence", "deflist"]
myst_heading_anchors = 4

# --- myst-nb: every tutorial is executed on each build ----------------------------------------------
nb_execution_mode = "force"
nb_execution_timeout = 120  # s per cell: the tutorials' runs take seconds
nb_execution_raise_on_error = True
nb_execution_show_tb = True
nb_merge_streams = True

# --- sphinx-gallery: the examples are executed and each draws its picture ----------------------------
sphinx_gallery_conf = {
    "examples_dirs": ["examples"],
    "gallery_dirs": ["gallery"],
    "filename_pattern": r"/plot_",
    "matplotlib_animations": False,
    "download_all_examples": False,
    "remove_config_comments": True,
    "abort_on_example_error": True,
    "reference_url": {"sphinx_gallery": None},
    "image_scrapers": ("matplotlib",),
    "show_memory": False,
    "within_subsection_order": "FileNameSortKey",
}

# --- autodoc -----------------------------------------------------------------------------------------
autodoc_default_options = {"members": True, "undoc-members": True, "show-inheritance": False}
autodoc_member_order = "bysource"
autodoc_typehints = "signature"
# ScenarioLike (skyreach.simulation) is written as a string annotation in the modules that import it
autodoc_type_aliases = {"ScenarioLike": "skyreach.simulation.ScenarioLike"}
autodoc_docstring_signature = True  # pybind11 puts the signature on the docstring's first line

# --- breathe over Doxygen (skyreach_docs runs doxygen into the build directory) -----------------------
breathe_projects = {"skyreach": str(DOCS / "_build" / "doxygen" / "xml")}
breathe_default_project = "skyreach"
breathe_default_members = ("members",)
skyreach_doxygen_input = [ROOT / "cpp" / "include" / "skyreach"]

# --- HTML --------------------------------------------------------------------------------------------
html_theme = "pydata_sphinx_theme"
html_title = f"skyreach {release}"
html_static_path = ["_static"]
html_favicon = "_static/favicon.svg"
html_css_files = ["skyreach.css"]
# The theme's light/dark switch starts from this (an empty mode is logged as a console error)
html_context = {"default_mode": "light"}
html_theme_options = {
    "navigation_with_keys": False,
    "show_toc_level": 2,
    "header_links_before_dropdown": 7,
    "use_edit_page_button": False,
}
html_sidebars = {"index": []}
html_show_sourcelink = False
html_copy_source = False

# The tutorials' Jupyter kernels inherit the environment: their figures go inline into the page.
os.environ["MPLBACKEND"] = "module://matplotlib_inline.backend_inline"
