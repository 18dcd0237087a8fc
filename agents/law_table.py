"""The force laws registered in this process, by id: the one table the registry
(``agents.law_registry``) fills and the numpy laws (``agents.laws``) read, so that
neither imports the other's caller.

Ids 0 and 1 are the built-ins (``agents.genome``); a registered law has an id from
:data:`FIRST_USER_ID` up. Ids are process-local.
"""

from __future__ import annotations

FIRST_USER_ID = 2
USER_LAWS: dict[int, object] = {}  # id -> agents.law_registry.ForceLaw


class LawError(ValueError):
    """An unknown, unimportable or malformed force law: one line for the user."""


def user_law(law_id: int):
    """The registered law with this id; :class:`LawError` if none."""
    try:
        return USER_LAWS[law_id]
    except KeyError:
        raise LawError(f"no force law has id {law_id} in this process (ids are "
                       "process-local; resolve the law by name)") from None
