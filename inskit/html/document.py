"""Which page a document gets, reading a document for it, and writing the page (one file).

A document is chosen by its ``schema``: a characterization report, a drift document
(``inskit simulate``), a validation report (``inskit validate``) or a fleet summary. Any other
schema is refused with one line naming the file and the schemas a page exists for.
"""

from __future__ import annotations

from pathlib import Path
from typing import Callable, Mapping

from ..docfile import check_output_path, read_document, write_text
from ..errors import FormatError, InputError, InskitError
from ..characterization.reportfile import FLEET_SCHEMA, REPORT_SCHEMA
from ..sim.predict import DRIFT_SCHEMA
from ..validate.document import SCHEMA as VALIDATION_SCHEMA

__all__ = ["HTML_SUFFIXES", "PAGE_SCHEMAS", "board_pages", "check_html_path", "page_html",
           "read_page_document", "write_page", "html_from_file"]

HTML_SUFFIXES = (".html", ".htm")


def _report(doc, source, page_dir=None):
    from .report import report_page

    return report_page(doc, source=source)


def _drift(doc, source, page_dir=None):
    from .drift import drift_page

    return drift_page(doc, source=source)


def _validation(doc, source, page_dir=None):
    from .validation import validation_page

    return validation_page(doc, source=source)


def _fleet(doc, source, page_dir=None):
    from .fleet import fleet_page

    return fleet_page(doc, source=source, page_dir=page_dir)


#: schema -> (what the document is, the page builder)
PAGE_SCHEMAS: dict[str, tuple[str, Callable]] = {
    REPORT_SCHEMA: ("characterization report", _report),
    DRIFT_SCHEMA: ("drift document", _drift),
    VALIDATION_SCHEMA: ("validation report", _validation),
    FLEET_SCHEMA: ("fleet summary", _fleet),
}


def check_html_path(path, *, inputs=()) -> Path:
    """``path`` as a Path if a page can be written there (.html/.htm, existing directory, not one
    of ``inputs``). Commands call it before their work, so a mistyped ``--html`` fails at once.

    Raises
    ------
    InputError
        Another suffix.
    OutputError
        The directory is missing, the path is a directory, or it is one of ``inputs``.
    """
    return check_output_path(path, "page", HTML_SUFFIXES, inputs=inputs)


def page_html(doc: Mapping, *, source: str | None = None, page_dir=None) -> str:
    """The self-contained HTML page of ``doc`` (one of :data:`PAGE_SCHEMAS`); ``page_dir`` is the
    folder it will be written to (a fleet page links each board's page relative to it).

    Raises
    ------
    FormatError
        ``doc`` is not a mapping with one of the schemas a page exists for.
    MissingFileError
        The bundled plotting library or page script is missing (a broken install).
    """
    if not isinstance(doc, Mapping):
        raise InputError(f"html: expected an inskit document (a mapping), got {type(doc).__name__}")
    schema = doc.get("schema")
    if schema not in PAGE_SCHEMAS:
        where = f"{source}: " if source else ""
        raise FormatError(f"html: {where}schema {schema!r} has no page; a page exists for "
                          + ", ".join(f"{s} ({w})" for s, (w, _) in PAGE_SCHEMAS.items()))
    return PAGE_SCHEMAS[schema][1](doc, source, None if page_dir is None else Path(page_dir)).render()


def read_page_document(path) -> dict:
    """Read a document a page exists for, whichever of :data:`PAGE_SCHEMAS` it has.

    Raises
    ------
    MissingFileError, FormatError
        As :func:`inskit.docfile.read_document`; a document of another schema is named as such.
    """
    # one read for every schema a page exists for: a missing, empty or binary file is named as
    # the document it is, not as the first kind of document tried
    try:
        return read_document(path, "document", tuple(PAGE_SCHEMAS))
    except FormatError as exc:
        msg = str(exc)
        if "schema" not in msg:  # not JSON, too large, binary...: as read_document says it
            raise
    head = msg.split(", expected")[0].split("; expected")[0]
    raise FormatError(f"{head}; a page exists for "
                      + ", ".join(f"{s} ({w})" for s, (w, _) in PAGE_SCHEMAS.items())) from None


def write_page(doc: Mapping, path, *, source: str | None = None, inputs=()) -> Path:
    """Write the page of ``doc`` to ``path`` (.html), atomically; returns the path.

    Raises
    ------
    InputError, OutputError
        As :func:`check_html_path`; OutputError also when the file cannot be written.
    FormatError
        As :func:`page_html`.
    """
    path = check_html_path(path, inputs=inputs)
    return write_text(page_html(doc, source=source, page_dir=path.resolve().parent), path, "page")


def board_pages(summary_doc: Mapping, *, on_page: Callable[[Path], None] | None = None) -> list[Path]:
    """Write the page of every characterized board whose page is missing or older than its
    report; returns the pages written. A report that cannot be read is skipped (its row on the
    fleet page says so)."""
    from .fleet import board_page_path

    written = []
    for b in summary_doc.get("boards") or []:
        rep = Path(b.get("report") or "")
        if b.get("status") == "failed" or not rep.is_file():
            continue
        page = board_page_path(rep)
        if page.is_file() and page.stat().st_mtime >= rep.stat().st_mtime:
            continue
        try:
            write_page(read_page_document(rep), page, source=str(rep), inputs=(rep,))
        except InskitError:
            continue
        written.append(page)
        if on_page is not None:
            on_page(page)
    return written


def html_from_file(path, out, *, on_board_page=None) -> Path:
    """``inskit html DOC -o PAGE``: read ``path`` (any document of :data:`PAGE_SCHEMAS`) and write
    its page to ``out``; returns ``out``.

    A fleet summary's page links each board's page: those missing or older than their report are
    written first, beside the reports (:func:`board_pages`; ``on_board_page(path)``
    is called for each).
    """
    out = check_html_path(out, inputs=(path,))
    doc = read_page_document(path)
    if doc.get("schema") == FLEET_SCHEMA:
        board_pages(doc, on_page=on_board_page)
    return write_page(doc, out, source=str(path), inputs=(path,))
