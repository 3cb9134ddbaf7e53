"""propcover.core: stage protocol, registry, DAG, hashing, content-addressed cache, runner,
executors, CLI, artifacts and viewer glue. Nothing here knows about propellers."""
from propcover.core.errors import PropcoverError

__all__ = ["PropcoverError"]
