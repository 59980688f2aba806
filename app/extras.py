"""Optional parts: a module that needs a package of an extra (``[viewer]``, ``[export]``, ``[ray]``) imports it as

    try:
        import viser
    except ImportError as exc:
        raise missing_extra("viewer", exc) from exc

so a missing one says which extra to install instead of a bare ImportError (the import stays visible to the
type checker)."""

from __future__ import annotations

from handretarget.errors import MissingExtra


def missing_extra(extra: str, exc: ImportError) -> MissingExtra:
    """The error for a package of ``extra`` that failed to import with ``exc``: the pip command that installs it."""
    return MissingExtra(f"{exc.name or exc} is not installed; it comes with the '{extra}' extra: "
                        f"pip install 'handretarget[{extra}]'")
