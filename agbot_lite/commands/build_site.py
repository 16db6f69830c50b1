"""``python -m agbot_lite build-site --out DIR``: the course as a static HTML site, offline.

The site is the README (home page), every page of ``docs/`` (with the chapter map) and every
stored notebook, rendered from its committed outputs (nothing is executed, nothing is
fetched: mkdocs + mkdocs-jupyter build from the files of the repository only).  Cells tagged
``solution`` are left out unless ``--with-solutions``; cells tagged ``remove-cell`` are left
out and cells tagged ``hide-input`` show their output only (hidden asserts).

The pages are staged in a temporary folder laid out like the repository (``index.md`` from
``README.md``, ``docs/``, ``notebooks/``), so the links the README and the docs already use
resolve on the site as they do on GitHub.
"""

from __future__ import annotations

import argparse
import shutil
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]


def _nav(repo: Path, notebooks: list[Path]) -> list:
    docs = sorted(p.name for p in (repo / "docs").glob("*.md"))
    first = [n for n in ("index.md", "install.md", "chapters.md", "instructors.md") if n in docs]
    rest = [n for n in docs if n not in first]
    return [
        {"Home": "index.md"},
        {"Documentation": [f"docs/{n}" for n in first + rest]},
        {"Notebooks": [f"notebooks/{p.name}" for p in notebooks]},
    ]


def build_site(
    out: Path,
    repo: Path = REPO,
    notebooks: list[Path] | None = None,
    with_solutions: bool = False,
) -> Path:
    """Build the site into ``out`` (a new or empty folder); return ``out``.

    Parameters
    ----------
    out : Path
        Target folder for the HTML; it must not exist or be empty.
    repo : Path, default=the repository this package lives in
        Where ``README.md``, ``docs/`` and ``notebooks/`` are read from.
    notebooks : list of Path or None, default=None
        The notebooks to render (default: every ``notebooks/*.ipynb``).
    with_solutions : bool, default=False
        Keep the cells tagged ``solution`` (an instructor's copy).
    """
    import yaml
    from mkdocs.commands.build import build
    from mkdocs.config import load_config

    from agbot_lite.commands.student_copy import require_empty_folder, strip_notebook

    out = require_empty_folder(out).resolve()
    repo = Path(repo)
    for needed in ("README.md", "docs", "notebooks"):
        if not (repo / needed).exists():
            raise FileNotFoundError(f"{repo / needed} does not exist (not a repository root?)")
    notebooks = sorted((repo / "notebooks").glob("*.ipynb")) if notebooks is None else notebooks
    remove_cells = ["remove-cell"] + ([] if with_solutions else ["solution"])
    with tempfile.TemporaryDirectory(prefix="agbot-site-") as tmp:
        stage = Path(tmp) / "site-src"
        (stage / "notebooks").mkdir(parents=True)
        shutil.copy(repo / "README.md", stage / "index.md")
        shutil.copytree(repo / "docs", stage / "docs")
        if (repo / "LICENSE").is_file():
            shutil.copy(repo / "LICENSE", stage / "LICENSE")
        for path in notebooks:
            shutil.copy(path, stage / "notebooks" / Path(path).name)
        config = {
            "site_name": "agbot_lite course",
            "docs_dir": str(stage),
            "site_dir": str(out),
            "use_directory_urls": False,
            # no Google fonts, no search index fetches: everything is served from the site
            "theme": {"name": "material", "font": False, "features": ["navigation.sections"]},
            "plugins": [
                {
                    "mkdocs-jupyter": {
                        "execute": False,
                        # the converter's cache would land in the working directory
                        "cache": False,
                        "include_source": True,
                        "ignore_h1_titles": True,
                        "remove_tag_config": {
                            "remove_cell_tags": remove_cells,
                            "remove_input_tags": ["hide-input"],
                        },
                    }
                }
            ],
            "markdown_extensions": ["tables", "toc", "admonition"],
            "validation": {
                "nav": {"omitted_files": "ignore"},
                "links": {"not_found": "warn", "absolute_links": "warn"},
            },
            "nav": _nav(repo, [Path(p) for p in notebooks]),
        }
        config_file = Path(tmp) / "mkdocs.yml"
        config_file.write_text(yaml.safe_dump(config, sort_keys=False))
        cfg = load_config(str(config_file), strict=True)
        build(cfg)
    if not with_solutions:
        # mkdocs also publishes the .ipynb files themselves: offer the student copy instead
        import nbformat

        for path in notebooks:
            target = out / "notebooks" / Path(path).name
            nbformat.write(strip_notebook(nbformat.read(path, as_version=4)), target)
    return out


def run(args: argparse.Namespace) -> int:
    """Run the ``build-site`` command.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed options (see :func:`register`).

    Returns
    -------
    int
        Exit status: 0 (errors raise, the CLI prints them as one ``error:`` line).
    """
    start = time.perf_counter()
    out = build_site(args.out, with_solutions=args.with_solutions)
    print(
        f"built the course site in {time.perf_counter() - start:.1f} s: open {out / 'index.html'}"
    )
    return 0


def register(subparsers) -> None:
    """Add the ``build-site`` sub-command and its options to the CLI.

    Parameters
    ----------
    subparsers : argparse._SubParsersAction
        From ``ArgumentParser.add_subparsers``; the new parser's ``func`` is :func:`run`.
    """
    parser = subparsers.add_parser(
        "build-site",
        help="build the course as a static HTML site (docs + stored notebooks), offline",
        description=(
            "Build a static HTML site from README.md, docs/ and the stored notebooks with "
            "mkdocs and mkdocs-jupyter. Nothing is executed or downloaded; broken internal "
            "links stop the build."
        ),
    )
    parser.add_argument("--out", type=Path, required=True, help="new or empty folder for the HTML")
    parser.add_argument(
        "--with-solutions",
        action="store_true",
        help="keep the cells tagged 'solution' (instructor's copy; default: left out)",
    )
    parser.set_defaults(func=run)
