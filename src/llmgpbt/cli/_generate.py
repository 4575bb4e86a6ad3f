"""``llmgpbt generate TASK``: LLM candidate trees, validated and fitness-filtered.

Also the LLM options shared with ``plan``: :func:`add_llm_arguments`,
:func:`provider_name` (resolves ``--provider auto``), :func:`llm_provider`,
:func:`llm_seconds` and :func:`answer_progress`.
"""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path
from typing import Any, Callable

from .._errors import ConfigError, LlmgpbtError, ProviderError
from ._common import (
    MAX_BATCH,
    add_out_option,
    add_world_options,
    bounded_float,
    bounded_int,
    episodes_int,
    positive_float,
    positive_int,
    print_json,
    seed_int,
    world_from_args,
)

_temperature = bounded_float(0.0, 2.0, name="temperature")
_top_p = bounded_float(0.0, 1.0, low_open=True, name="top_p")
_batch = bounded_int(1, MAX_BATCH, name="batch")


def add_parser(sub) -> argparse.ArgumentParser:
    p = sub.add_parser(
        "generate",
        help="ask an LLM for behaviour trees, validate them and keep the fit ones",
        description=(
            "Build a planning prompt from the world's skills, ask an LLM (local model, OpenAI-compatible "
            "server or recorded answers) for trees, send invalid answers back with their problems, "
            "evaluate the valid trees in the world and keep those at or above the threshold."
        ),
    )
    p.add_argument("task", metavar="TASK", nargs="?", default=None,
                   help='the task in plain language, e.g. "Take the cube to the place table." (omit it to use the '
                        "world's own task)")
    add_world_options(p)
    f = add_llm_arguments(p)
    f.add_argument("-n", type=int, default=10, dest="n", help="trees to accept (default 10)")
    f.add_argument("--episodes", type=episodes_int, default=1, help="episodes per fitness evaluation (default 1)")
    p.add_argument("--print-prompt", action="store_true", help="print the system and user messages and exit")
    p.add_argument("--json", action="store_true", help='one JSON object: {"trees": [...], "stats": {...}}')
    p.add_argument("--quiet", action="store_true", help="no progress on stderr")
    return p


def _add_provider_arguments(p: argparse.ArgumentParser) -> None:
    from ..llm import LocalProvider

    g = p.add_argument_group("provider")
    g.add_argument("--provider", default=None,
                   help="auto (default: openai if $OPENAI_API_KEY is set, else an OpenAI-compatible server on "
                        "this machine's loopback (Ollama, llama.cpp, LM Studio, vLLM ports), else the embedded "
                        "model), local, openai or replay")
    g.add_argument("--model", default=None, help="model name (openai: default gpt-4o) or GGUF path (local)")
    g.add_argument("--base-url", default=None, help="OpenAI-compatible server, e.g. http://127.0.0.1:11434/v1 (Ollama)")
    g.add_argument("--api-key-env", default=None, metavar="VAR",
                   help="environment variable holding the API key (default OPENAI_API_KEY; not needed with --base-url)")
    g.add_argument("--timeout", type=positive_float, default=None, metavar="SECONDS",
                   help="wall-clock limit of each request attempt (openai; default 60)")
    g.add_argument("--retries", type=positive_int, default=None,
                   help="tries per request on 429/5xx/timeouts (openai; default 5)")
    g.add_argument("--responses", default=None, metavar="FILE", help="recorded answers to replay (--provider replay)")
    add_out_option(g, "file", flags=("--record",), help="write every answer to FILE (replayable)")
    g.add_argument("--cache-dir", default=None, metavar="DIR",
                   help="answer cache (default $LLMGPBT_CACHE_DIR or ~/.cache/llmgpbt/answers)")
    g.add_argument("--no-cache", action="store_true", help="do not read or write the answer cache")
    g.add_argument("--grammar", action=argparse.BooleanOptionalAction, default=None,
                   help="constrain sampling with a GBNF grammar of the skills (default: on for local)")
    g.add_argument("--llm-seconds", type=positive_float, default=None, metavar="SECONDS",
                   help="time limit of the LLM phase: then stop asking and keep the trees so far "
                        f"(default {LocalProvider.default_seconds:g} s with the embedded model, none otherwise)")


def add_llm_arguments(p: argparse.ArgumentParser) -> argparse._ArgumentGroup:
    """The provider, prompt and filter options shared by ``generate`` and ``plan``; returns the filter group."""
    _add_provider_arguments(p)
    q = p.add_argument_group("prompt and sampling")
    q.add_argument("--prompt", default=None, choices=("minimal", "detailed"),
                   help="minimal: skills and format; detailed: plus the robot facts (default minimal; when "
                        "replaying --responses FILE, the recording's own variant)")
    q.add_argument("--robot", default=None, help='who the planner plans for (default "a robot")')
    q.add_argument("--image", default=None, metavar="PATH",
                   help="environment picture (PNG/JPEG) attached to the task; 'none' for no image "
                        "(default: a top view rendered from the world)")
    q.add_argument("--temperature", type=_temperature, default=1.2, help="sampling temperature, 0-2 (default 1.2)")
    q.add_argument("--top-p", type=_top_p, default=0.95, help="nucleus sampling, (0, 1] (default 0.95)")
    q.add_argument("--max-tokens", type=positive_int, default=1024, help="answer length limit (default 1024)")
    q.add_argument("--seed", type=seed_int, default=0, help="seed of the requests (default 0; same seed, same answers)")
    f = p.add_argument_group("validation and filter")
    f.add_argument("--threshold", default=None,
                   help="accept fitness >= T (e.g. -30), or a quantile of the valid trees (q0.75 or 75%%); default: every valid tree")
    f.add_argument("--max-attempts", type=positive_int, default=3,
                   help="answers per tree, follow-ups included (default 3)")
    # plan's --budget is its episode budget: there only --answer-budget names this one
    f.add_argument("--answer-budget", "--budget", type=positive_int, default=None, dest="budget",
                   help="total LLM answers allowed (default max(4n, n*max-attempts))")
    f.add_argument("--batch-size", type=_batch, default=None,
                   help=f"first answers per round, 1-{MAX_BATCH} (default: trees still missing)")
    f.add_argument("--lenient", action="store_true", help="accept a tree surrounded by prose (default: reject and ask again)")
    return f


def _load_image(args: argparse.Namespace, world: Any) -> tuple[Any, str]:
    """(Image or None, description for the stats)."""
    from ..llm import Image

    if args.image is not None:
        if args.image.lower() == "none":
            return None, "none"
        try:
            data = Path(args.image).read_bytes()
        except OSError as exc:
            raise ConfigError(f"--image {args.image!r}: {exc.strerror or exc}") from None
        try:
            return Image.from_bytes(data), args.image
        except ConfigError as exc:
            raise ConfigError(f"--image {args.image!r}: {exc}") from None
    try:
        from ..export import render_world_png  # provided by the export package
    except ImportError:
        print("llmgpbt generate: note: no world renderer available (llmgpbt.export.render_world_png); "
              "sending no image (use --image PATH)", file=sys.stderr)
        return None, "none (no renderer)"
    try:
        return Image.from_bytes(render_world_png(world)), "rendered"
    except (LlmgpbtError, NotImplementedError) as exc:
        print(f"llmgpbt generate: note: cannot render the world ({exc}); sending no image", file=sys.stderr)
        return None, "none (render failed)"


def _check_openai_only(args: argparse.Namespace, name: str) -> None:
    for flag, value in (("--base-url", args.base_url), ("--api-key-env", args.api_key_env),
                        ("--timeout", args.timeout), ("--retries", args.retries)):
        if value is not None:
            raise ConfigError(f"{flag} is an option of --provider openai, not {name}")


def _provider(args: argparse.Namespace, name: str) -> Any:
    from ..llm import RetryPolicy, make_provider

    opts: dict[str, Any] = {"model": args.model}
    if name == "openai":
        opts.update(base_url=args.base_url, api_key_env=args.api_key_env, timeout=args.timeout,
                    retry=RetryPolicy(attempts=args.retries) if args.retries is not None else None,
                    send_grammar=True if args.grammar else None)
    else:
        _check_openai_only(args, name)
    if name == "replay":
        if args.model is not None:
            raise ConfigError("--model is not an option of --provider replay (the file names its model)")
        opts = {"responses": args.responses}
        if args.responses is None:
            raise ConfigError("--provider replay needs --responses FILE (recorded answers)")
    elif args.responses is not None:
        raise ConfigError("--responses FILE is for --provider replay")
    return make_provider(name, **opts)


def llm_provider(args: argparse.Namespace, name: str, world: Any, image: Any) -> tuple[Any, Any, str | None]:
    """(provider wrapped in its cache and recorder, the cache or None, the grammar or None) from the options."""
    from ..llm import CachedProvider, RecordingProvider, build_gbnf

    catalogue = world.catalogue
    use_grammar = args.grammar if args.grammar is not None else (name == "local")
    grammar = build_gbnf(list(catalogue.actions), list(catalogue.conditions), form="list") if use_grammar else None
    provider = _provider(args, name)
    cache = None
    if not args.no_cache and name != "replay":
        provider = cache = CachedProvider(provider, args.cache_dir)
    if args.record:
        meta = {
            "world": world.name,
            "scenario": dict(world.options).get("scenario"),
            "prompt_variant": args.prompt,
            "image": _image_ref(args.image, args.record) if image is not None else None,
        }
        if image is not None:
            meta["image_sha256"] = image.sha256
        provider = RecordingProvider(provider, args.record, meta)
    return provider, cache, grammar


def _explicit_choice(args: argparse.Namespace) -> tuple[str, str] | None:
    """(provider, reason) when the other options already say which provider is meant."""
    if args.responses is not None:
        return "replay", "--responses given"
    if args.base_url is not None:
        return "openai", "--base-url given"
    return None


def _recorded_variant(path: str) -> str | None:
    """The prompt variant a recording was made with (``None`` if it does not say or cannot be read)."""
    from ..llm import PROMPT_VARIANTS, load_recording, prompt_signature

    try:
        rec = load_recording(path)
    except ProviderError:  # said by the replay provider, after the checks of the other options
        return None
    variant = rec.meta.get("prompt_variant") or (prompt_signature(rec.system)[0] if rec.system else None)
    return variant if variant in PROMPT_VARIANTS else None


def prompt_variant(args: argparse.Namespace) -> str:
    """``--prompt``, else the variant the replayed recording was made with, else ``minimal``; stored in ``args``."""
    if args.prompt is None:
        recorded = None
        if args.responses is not None and args.provider in (None, "auto", "replay"):
            recorded = _recorded_variant(args.responses)
        if recorded is not None:
            print(f"llmgpbt {getattr(args, 'command', None) or 'llm'}: the {recorded} prompt, as in the "
                  "recording (--prompt to choose)", file=sys.stderr)
        args.prompt = recorded or "minimal"
    return args.prompt


def provider_name(args: argparse.Namespace, *, env: Any = None, probe: Any = None) -> str:
    """The provider to use; ``auto`` (the default) is resolved here and the choice said on stderr.

    For a local server found by ``auto``, ``args.base_url`` (and
    ``args.model`` unless given) are filled in from the choice; ``args.prompt``
    is resolved too (:func:`prompt_variant`).
    """
    from .._errors import UnknownNameError
    from ..llm import AUTO, DEFAULT_PROVIDER, choose_provider, provider_names

    prompt_variant(args)
    name = args.provider or DEFAULT_PROVIDER
    if name != AUTO:
        if name not in provider_names():
            raise UnknownNameError("LLM provider", name, [*provider_names(), AUTO])
        return name
    explicit = _explicit_choice(args)
    if explicit is not None:
        name, reason = explicit
        note = f"LLM provider {name} ({reason}); choose another with --provider local|openai|replay"
    else:
        choice = choose_provider(os.environ if env is None else env, probe,
                                 api_key_env=args.api_key_env or "OPENAI_API_KEY")
        name, note = choice.name, choice.describe()
        if choice.base_url:
            args.base_url = choice.base_url
            args.model = args.model or choice.model
    print(f"llmgpbt {getattr(args, 'command', None) or 'llm'}: {note}", file=sys.stderr)
    return name


def llm_seconds(args: argparse.Namespace, provider: Any) -> float | None:
    """The LLM phase's time limit: ``--llm-seconds``, else the provider's suggestion (embedded model: 20 s)."""
    from ..llm import default_llm_seconds

    return args.llm_seconds if args.llm_seconds is not None else default_llm_seconds(provider)


def answer_progress(prefix: str, stream: Any = None, quiet: bool = False) -> Callable[[Any], None] | None:
    """An ``on_answer`` callback printing one line per LLM answer (``None`` when quiet)."""
    if quiet:
        return None

    def on_answer(event: Any) -> None:
        print(f"{prefix}: {event.describe()}", file=stream or sys.stderr, flush=True)

    return on_answer


def _check_task(args: argparse.Namespace, world: Any) -> None:
    from ..pipeline import task_text  # the one rule for empty and omitted tasks, shared with plan

    args.task = task_text(args.task, world)
    if args.n < 1:
        raise ConfigError(f"-n must be at least 1, not {args.n}")


def run(args: argparse.Namespace) -> int:
    from ..llm import LocalProvider, Sampling, Threshold, build_prompt, collect_trees, prompt_example
    from ..pipeline import filter_evaluator

    threshold = Threshold.parse(args.threshold)
    world = world_from_args(args)
    _check_task(args, world)
    robot = args.robot or world.robot_description
    image, image_note = _load_image(args, world) if not args.print_prompt or args.image else (None, "none")
    name = provider_name(args)
    provider, cache, grammar = (None, None, None) if args.print_prompt else llm_provider(args, name, world, image)
    # the prompt's format example is the provider's choice (the embedded model gets one it cannot copy)
    example = prompt_example(provider if provider is not None else LocalProvider if name == "local" else None)
    prompt = build_prompt(world.catalogue, args.task, variant=prompt_variant(args), image=image, robot=robot,
                          example=example)
    if args.print_prompt:
        sys.stdout.write(prompt.system + "\n--- user ---\n" + prompt.user + "\n")
        if image is not None:
            sys.stdout.write(f"--- image: {image.mime}, {len(image.data)} bytes ---\n")
        return 0
    result = collect_trees(
        provider, prompt, world.catalogue, filter_evaluator(world, args.seed, args.episodes), args.n,
        threshold=threshold, budget=args.budget, batch_size=args.batch_size, max_attempts=args.max_attempts,
        sampling=Sampling(args.temperature, args.top_p, args.max_tokens, grammar), seed=args.seed,
        allow_prose=args.lenient, episodes_per_evaluation=args.episodes, seconds=llm_seconds(args, provider),
        on_answer=answer_progress("llmgpbt generate", quiet=args.quiet),
    )
    stats = result.to_stats()
    stats["acceptance"]["threshold"] = threshold.to_json()
    stats.update({"provider": name, "model": getattr(provider, "model", None), "prompt": args.prompt,
                  "image": image_note, "seed": args.seed, "grammar": grammar is not None})
    if cache is not None:
        stats["cache"] = {"hits": cache.hits, "misses": cache.misses}
    if args.json:
        print_json({"trees": [t.to_dict() for t in result.accepted], "stats": stats})
    else:
        _print_table(result, stats, threshold)
    if len(result.accepted) < args.n:
        why = " (the --llm-seconds time limit was reached)" if result.timed_out else ""
        print(f"llmgpbt generate: accepted {len(result.accepted)} of {args.n} trees "
              f"({stats['answers']} answers spent of the budget){why}", file=sys.stderr)
    return 0 if result.accepted else 1


def _image_ref(image_arg: str | None, record: str) -> str | None:
    if not image_arg or image_arg.lower() == "none":
        return None
    try:
        return os.path.relpath(os.path.abspath(image_arg), os.path.dirname(os.path.abspath(record)))
    except ValueError:  # another drive (Windows)
        return os.path.abspath(image_arg)


def _print_table(result: Any, stats: dict, threshold: Any) -> None:
    for i, t in enumerate(result.accepted, 1):
        done = "completed" if t.completed else "incomplete"
        print(f"{i:>3}  {t.fitness:>10.4f}  {done:<10}  {t.compact}")
    acc = stats["acceptance"]
    problems = ", ".join(f"{k} {v}" for k, v in stats["problems"].items()) or "none"
    print(f"accepted {acc['accepted']} of {acc['requested']} ({threshold.describe()}); "
          f"{stats['answers']} answers in {stats['requests']} requests, {stats['valid']} valid, "
          f"{stats['attempts']['gave_up']} given up; problems: {problems}; "
          f"{stats['episodes']} episodes")
