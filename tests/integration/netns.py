"""The network-namespace hosts now live in the package (``daedalus.netns``), so that
``daedalus bench scale --netns`` can use them too; the tests import them from here."""

from daedalus.netns import *  # noqa: F401,F403
from daedalus.netns import (  # noqa: F401  (names the tests use directly)
    PREFIX,
    SUBNET,
    Host,
    NetnsError,
    Network,
    cleanup_leftovers,
    namespace_pids,
    skip_unless_available,
    stop_namespace_processes,
    unavailable_reason,
)
