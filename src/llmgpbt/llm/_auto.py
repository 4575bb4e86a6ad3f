"""``--provider auto``: which LLM to use when the user did not say.

In order: an API key in the environment -> ``openai``; else an
OpenAI-compatible server already running on this machine's loopback at a
usual port (Ollama 11434, llama.cpp server 8080, LM Studio 1234, vLLM 8000),
probed with ``GET http://127.0.0.1:PORT/v1/models`` within a short total
deadline -> that server and its first model; else the embedded model
(``local``).  Only the loopback address is ever probed.
"""

from __future__ import annotations

import http.client
import json
import threading
import time
from dataclasses import dataclass
from typing import Callable, Mapping, Sequence

__all__ = ["Choice", "choose_provider", "probe_models", "LOOPBACK_SERVERS"]

_LOOPBACK = "127.0.0.1"  # never another host: the probe must not leave this machine
#: the usual ports of local OpenAI-compatible servers, in the order they are preferred
LOOPBACK_SERVERS: tuple[tuple[int, str], ...] = (
    (11434, "Ollama"), (8080, "llama.cpp server"), (1234, "LM Studio"), (8000, "vLLM"),
)
_MAX_MODELS_BODY = 256 * 1024

Probe = Callable[[int, float], "list[str] | None"]


@dataclass(frozen=True)
class Choice:
    """The provider ``auto`` chose: its ``name``, why, and the server and model for ``openai``."""

    name: str
    reason: str
    base_url: str | None = None
    model: str | None = None

    def describe(self) -> str:
        """One line for stderr: what was chosen, why, and how to choose another."""
        where = f" at {self.base_url}" if self.base_url else ""
        model = f", model {self.model}" if self.model else ""
        return (f"LLM provider {self.name}{where}{model} ({self.reason}); "
                "choose another with --provider local|openai|replay")


def probe_models(port: int, timeout: float) -> list[str] | None:
    """Model ids served by an OpenAI-compatible server on ``127.0.0.1:port``; ``None`` when none answers."""
    conn = None
    try:
        conn = http.client.HTTPConnection(_LOOPBACK, int(port), timeout=timeout)
        conn.request("GET", "/v1/models", headers={"accept": "application/json"})
        response = conn.getresponse()
        if response.status != 200:
            return None
        body = response.read(_MAX_MODELS_BODY + 1)
        if len(body) > _MAX_MODELS_BODY:
            return None
        data = json.loads(body)
        models = data.get("data") if isinstance(data, dict) else None
        if not isinstance(models, list):
            return None
        return [m["id"] for m in models if isinstance(m, dict) and isinstance(m.get("id"), str) and m["id"]]
    except (OSError, ValueError, http.client.HTTPException):
        return None
    finally:
        if conn is not None:
            conn.close()


def _probe_all(ports: Sequence[int], probe: Probe, timeout: float) -> dict[int, list[str]]:
    """Probe every port at once; what answered within ``timeout`` seconds in total."""
    found: dict[int, list[str]] = {}
    lock = threading.Lock()

    def one(port: int) -> None:
        try:
            models = probe(port, timeout)
        except Exception:  # noqa: BLE001 - a failing probe means no usable server there
            models = None
        if models:
            with lock:
                found[port] = models

    threads = [threading.Thread(target=one, args=(p,), daemon=True, name=f"llmgpbt-probe-{p}") for p in ports]
    for t in threads:
        t.start()
    end = time.monotonic() + timeout
    for t in threads:
        t.join(max(0.0, end - time.monotonic()))
    with lock:
        return dict(found)


def choose_provider(
    env: Mapping[str, str],
    probe: Probe | None = None,
    *,
    api_key_env: str = "OPENAI_API_KEY",
    servers: Sequence[tuple[int, str]] | None = None,
    timeout: float = 0.3,
) -> Choice:
    """The provider for ``--provider auto`` (see the module docstring).

    ``probe(port, timeout)`` lists a server's models (default
    :func:`probe_models`); ``servers`` are (port, label) pairs in order of
    preference (default :data:`LOOPBACK_SERVERS`); ``timeout`` is the total
    time of all probes (they run at once).
    """
    servers = LOOPBACK_SERVERS if servers is None else servers
    if env.get(api_key_env, "").strip():
        return Choice("openai", f"${api_key_env} is set")
    found = _probe_all([p for p, _ in servers], probe or probe_models, timeout)
    for port, label in servers:
        if port in found:
            return Choice("openai", f"an OpenAI-compatible server ({label}?) answers on {_LOOPBACK}:{port}",
                          base_url=f"http://{_LOOPBACK}:{port}/v1", model=found[port][0])
    return Choice("local", f"no ${api_key_env} and no local server on ports "
                           f"{', '.join(str(p) for p, _ in servers)}: the embedded model")
