"""Which running node is which (no ROS): a node's fully-qualified name, a per-process instance id
and its start time, and the judgement, from another node's /diagnostics values, of whether a second
node of the same name runs and which of the two is the younger (the one that must refuse)."""
from __future__ import annotations

import math
import os
import time

__all__ = ["NodeInstance"]


class NodeInstance:
    """This node's identity as its /diagnostics values state it (`node`, `instance`, `started_unix_s`)."""

    def __init__(self, fqn: str):
        self.fqn = fqn
        self.instance = f"{os.getpid()}-{os.urandom(4).hex()}"
        self.started_unix_s = time.time()

    def as_values(self) -> dict:
        return {"node": self.fqn, "instance": self.instance, "started_unix_s": round(self.started_unix_s, 6)}

    def other(self, values) -> tuple[str, bool] | None:
        """For the diagnostics `values` of a status: (its instance id, True if that node is the older
        one) when it is another instance of this node's name, else None. The younger one has the later
        `started_unix_s` (ties: the larger instance id); an unreadable start time counts as older."""
        other = values.get("instance")
        if values.get("node") != self.fqn or other in (None, self.instance):
            return None
        try:
            other_start = float(values.get("started_unix_s", "nan"))
        except ValueError:
            other_start = float("nan")
        older = (other_start, other) < (self.started_unix_s, self.instance) if math.isfinite(other_start) else True
        return other, older

    def duplicate_message(self, other: str, older: bool) -> str:
        """The warning about the other instance `other` (older: this node is the duplicate)."""
        where = f"ROS domain {os.environ.get('ROS_DOMAIN_ID', '0')}"
        if older:
            return (f"another node named {self.fqn} (instance {other}) is already running in {where}; "
                    "stop it, or start this one under another name (-r __node:=OTHER_NAME)")
        return (f"a second node named {self.fqn} (instance {other}) appeared in {where}; "
                "it is the younger one and will refuse to run")
