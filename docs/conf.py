"""Sphinx configuration of the rollbot_gym documentation (``bash scripts/docs.sh`` builds it).

Pages are Markdown (MyST); the API reference is autodoc over the package's reStructuredText
docstrings. Before Sphinx reads the sources, ``builder-inited`` runs the generators of
``docs/_scripts/``: one page per registered env ID from ``RollbotEnv``'s docstring
(``environments/``) and the CLI reference from the argparse parsers (``guides/cli.md``). Their
output is not committed (``.gitignore``). Equations are typeset by MathJax 2 copied from Debian's
``libjs-mathjax`` into the built site, so the site needs no network (``ROLLBOT_MATHJAX`` names
another copy of MathJax 2). A figure that the prose quotes is a MyST substitution read from the
generated table that measured it (``docs/_scripts/numbers_of_results.py``).
"""

from __future__ import annotations

import os
import shutil
import sys
from pathlib import Path

DOCS = Path(__file__).resolve().parent
ROOT = DOCS.parent
sys.path.insert(0, str(ROOT))  # this checkout's package, whatever else is installed
sys.path.insert(0, str(DOCS / "_scripts"))

import numbers_of_results  # noqa: E402  (docs/_scripts/, on the path above)

import rollbot_gym  # noqa: E402  (after sys.path puts this checkout first)

project = "rollbot_gym"
author = "the rollbot_gym developers"
copyright = "2026, the rollbot_gym developers"
release = version = rollbot_gym.__version__

extensions = [
    "myst_parser",
    "sphinx.ext.autodoc",
    "sphinx.ext.autosummary",
    "sphinx.ext.mathjax",
]
source_suffix = {".rst": "restructuredtext", ".md": "markdown"}
exclude_patterns = ["_build", "_scripts", "_templates", "**/README.md"]
templates_path = ["_templates"]
root_doc = "index"

# -- MyST ----------------------------------------------------------------------------------------
myst_enable_extensions = ["dollarmath", "amsmath", "colon_fence", "deflist", "substitution"]
myst_heading_anchors = 3  # every h1-h3 gets a slug, so [text](page.md#slug) is checked at build time
myst_update_mathjax = False  # the MathJax 2 configuration below is ours
# {{ name }} in a page: a measured figure read from the generated table that holds it (_scripts/numbers_of_results.py)
myst_substitutions = numbers_of_results.substitutions(ROOT)

# -- autodoc ---------------------------------------------------------------------------------------
autosummary_generate = True
autosummary_imported_members = False
# Type hints in the signatures (the docstrings are prose, not :param: lists); a long signature gets
# one parameter a line.
autodoc_typehints = "signature"
maximum_signature_line_length = 100
smartquotes_action = "qe"  # curly quotes and ellipses, but "--env-id" stays two hyphens
add_module_names = False  # "train(...)" under rollbot_gym.training.run, not the full dotted name again
autodoc_member_order = "bysource"
autodoc_inherit_docstrings = False  # an override without a docstring of its own gets none (not Gymnasium's)
autodoc_default_options = {"members": True, "undoc-members": True, "show-inheritance": True}
# Nothing is mocked: the modules import as they are (the train and plots extras; Ray only inside functions).

# -- HTML ----------------------------------------------------------------------------------------
html_theme = "furo"
html_title = f"rollbot_gym {release}"
html_static_path = ["_static"]
html_css_files = ["rollbot.css"]
html_favicon = "_static/favicon.png"  # a frame of controller_line.gif (browsers ask for one: no 404 in the console)
html_show_sourcelink = False
html_last_updated_fmt = None
html_theme_options = {"navigation_with_keys": True}

# -- math, offline ---------------------------------------------------------------------------------
MATHJAX_SOURCES = [os.environ.get("ROLLBOT_MATHJAX", ""), "/usr/share/javascript/mathjax", "/usr/share/mathjax"]
MATHJAX_PARTS = [
    "MathJax.js",
    "config/TeX-AMS_CHTML.js",
    "extensions",
    "jax/input",
    "jax/element",
    "jax/output/CommonHTML",
    "jax/output/PreviewHTML",
    "jax/output/NativeMML",
    "fonts/HTML-CSS/TeX/woff",
    "localization/en",
]
MATHJAX = next((Path(p) for p in MATHJAX_SOURCES if p and (Path(p) / "MathJax.js").is_file()), None)
if MATHJAX is not None:
    mathjax_path = "mathjax/MathJax.js?config=TeX-AMS_CHTML"  # relative to _static/
    mathjax2_config = {"messageStyle": "none", "TeX": {"equationNumbers": {"autoNumber": "none"}}}
# else Sphinx's default, MathJax from its CDN: an offline browser cannot load it, and the browser
# test reports the equations unrendered (setup() says so at build time).


def copy_mathjax(app, exception) -> None:
    """MathJax 2 into ``_static/mathjax`` of the built site (only the parts the pages load)."""
    if exception is not None or app.builder.format != "html":
        return
    target = Path(app.outdir) / "_static" / "mathjax"
    for part in MATHJAX_PARTS:
        source = MATHJAX / part
        if source.is_dir():
            shutil.copytree(source, target / part, dirs_exist_ok=True)
        else:
            (target / part).parent.mkdir(parents=True, exist_ok=True)
            shutil.copyfile(source, target / part)


def generate_pages(app) -> None:
    """The env pages and the CLI reference, written before Sphinx looks for its sources."""
    import gen_cli
    import gen_env_pages

    gen_env_pages.write_pages(DOCS / "environments")
    gen_cli.write_page(DOCS / "guides" / "cli.md")


def describe_env_class(app, what, name, obj, options, lines) -> None:
    """``RollbotEnv``'s docstring is Markdown in Gymnasium's sections: the env pages render it (from
    the same docstring); in the API reference it is its summary and a link to them."""
    if what == "class" and name.rsplit(".", 1)[-1] == "RollbotEnv" and lines:
        summary = lines[0]
        lines[:] = [
            summary,
            "",
            "Its description in Gymnasium's sections (action and observation spaces, rewards, starting "
            "state, episode end, ``info``, arguments, version history) is rendered on each environment's "
            "page: :doc:`/environments/index`.",
            "",
        ]


def setup(app):
    app.connect("builder-inited", generate_pages)
    app.connect("autodoc-process-docstring", describe_env_class)
    if MATHJAX is None:
        from sphinx.util import logging  # info, not a warning: a warning fails the build

        logging.getLogger(__name__).info(
            "no MathJax 2 here (apt-get install libjs-mathjax, or set "
            "ROLLBOT_MATHJAX): the pages load Sphinx's default MathJax from its CDN"
        )
    else:
        app.connect("build-finished", copy_mathjax)
    return {"parallel_read_safe": True}
