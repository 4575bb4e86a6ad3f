"""``llmgpbt generate TASK``: LLM candidate trees, validated and fitness-filtered."""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path
from typing import Any

from .._errors import ConfigError, LlmgpbtError
from ._common import add_world_options, print_json, world_from_args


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
    p.add_argument("task", metavar="TASK", help='the task in plain language, e.g. "Take the cube to the place table."')
    add_world_options(p)
    f = add_llm_arguments(p)
    f.add_argument("-n", type=int, default=10, dest="n", help="trees to accept (default 10)")
    f.add_argument("--episodes", type=int, default=1, help="episodes per fitness evaluation (default 1)")
    p.add_argument("--print-prompt", action="store_true", help="print the system and user messages and exit")
    p.add_argument("--json", action="store_true", help='one JSON object: {"trees": [...], "stats": {...}}')
    return p


def add_llm_arguments(p: argparse.ArgumentParser) -> argparse._ArgumentGroup:
    """The provider, prompt and filter options shared by ``generate`` and ``plan``; returns the filter group."""
    g = p.add_argument_group("provider")
    g.add_argument("--provider", default=None, help="local (default), openai or replay")
    g.add_argument("--model", default=None, help="model name (openai: default gpt-4o) or GGUF path (local)")
    g.add_argument("--base-url", default=None, help="OpenAI-compatible server, e.g. http://127.0.0.1:11434/v1 (Ollama)")
    g.add_argument("--api-key-env", default=None, metavar="VAR",
                   help="environment variable holding the API key (default OPENAI_API_KEY; not needed with --base-url)")
    g.add_argument("--timeout", type=float, default=None, help="seconds per request (openai; default 60)")
    g.add_argument("--retries", type=int, default=None, help="tries per request on 429/5xx/timeouts (openai; default 5)")
    g.add_argument("--responses", default=None, metavar="FILE", help="recorded answers to replay (--provider replay)")
    g.add_argument("--record", default=None, metavar="FILE", help="write every answer to FILE (replayable)")
    g.add_argument("--cache-dir", default=None, metavar="DIR",
                   help="answer cache (default $LLMGPBT_CACHE_DIR or ~/.cache/llmgpbt/answers)")
    g.add_argument("--no-cache", action="store_true", help="do not read or write the answer cache")
    g.add_argument("--grammar", action=argparse.BooleanOptionalAction, default=None,
                   help="constrain sampling with a GBNF grammar of the skills (default: on for local)")
    q = p.add_argument_group("prompt and sampling")
    q.add_argument("--prompt", default="minimal", choices=("minimal", "detailed"),
                   help="minimal: skills and format; detailed: plus the robot facts (default minimal)")
    q.add_argument("--robot", default=None, help='who the planner plans for (default "a robot")')
    q.add_argument("--image", default=None, metavar="PATH",
                   help="environment picture (PNG/JPEG) attached to the task; 'none' for no image "
                        "(default: a top view rendered from the world)")
    q.add_argument("--temperature", type=float, default=1.2, help="sampling temperature (default 1.2)")
    q.add_argument("--top-p", type=float, default=0.95, help="nucleus sampling (default 0.95)")
    q.add_argument("--max-tokens", type=int, default=1024, help="answer length limit (default 1024)")
    q.add_argument("--seed", type=int, default=0, help="seed of the requests (default 0; same seed, same answers)")
    f = p.add_argument_group("validation and filter")
    f.add_argument("--threshold", default=None,
                   help="accept fitness >= T (e.g. -30), or a quantile of the valid trees (q0.75 or 75%%); default: every valid tree")
    f.add_argument("--max-attempts", type=int, default=3, help="answers per tree, follow-ups included (default 3)")
    f.add_argument("--budget", type=int, default=None, help="total LLM answers allowed (default max(4n, n*max-attempts))")
    f.add_argument("--batch-size", type=int, default=None, help="first answers per round (default: trees still missing)")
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


def _provider(args: argparse.Namespace, name: str) -> Any:
    from ..llm import RetryPolicy, make_provider

    opts: dict[str, Any] = {"model": args.model}
    if name == "openai":
        opts.update(base_url=args.base_url, api_key_env=args.api_key_env, timeout=args.timeout,
                    retry=RetryPolicy(attempts=args.retries) if args.retries is not None else None,
                    send_grammar=True if args.grammar else None)
    else:
        for flag, value in (("--base-url", args.base_url), ("--api-key-env", args.api_key_env),
                            ("--timeout", args.timeout), ("--retries", args.retries)):
            if value is not None:
                raise ConfigError(f"{flag} is an option of --provider openai, not {name}")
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


def provider_name(args: argparse.Namespace) -> str:
    from ..llm import DEFAULT_PROVIDER, provider_names

    name = args.provider or DEFAULT_PROVIDER
    if name not in provider_names():
        from .._errors import UnknownNameError

        raise UnknownNameError("LLM provider", name, provider_names())
    return name


def run(args: argparse.Namespace) -> int:
    from ..pipeline import filter_evaluator
    from ..llm import Sampling, Threshold, build_prompt, collect_trees

    for flag, value, low in (("-n", args.n, 1), ("--max-attempts", args.max_attempts, 1), ("--episodes", args.episodes, 1),
                             ("--max-tokens", args.max_tokens, 1)):
        if value < low:
            raise ConfigError(f"{flag} must be at least {low}, not {value}")
    threshold = Threshold.parse(args.threshold)
    name = provider_name(args)
    world = world_from_args(args)
    catalogue = world.catalogue
    robot = args.robot or getattr(world, "robot_description", None)
    image, image_note = _load_image(args, world) if not args.print_prompt or args.image else (None, "none")
    prompt = build_prompt(catalogue, args.task, variant=args.prompt, image=image, robot=robot)
    if args.print_prompt:
        sys.stdout.write(prompt.system + "\n--- user ---\n" + prompt.user + "\n")
        if image is not None:
            sys.stdout.write(f"--- image: {image.mime}, {len(image.data)} bytes ---\n")
        return 0

    provider, cache, grammar = llm_provider(args, name, world, image)
    result = collect_trees(
        provider, prompt, catalogue, filter_evaluator(world, args.seed, args.episodes), args.n,
        threshold=threshold, budget=args.budget, batch_size=args.batch_size, max_attempts=args.max_attempts,
        sampling=Sampling(args.temperature, args.top_p, args.max_tokens, grammar), seed=args.seed,
        allow_prose=args.lenient, episodes_per_evaluation=args.episodes,
    )
    stats = result.to_stats()
    stats["acceptance"]["threshold"] = threshold.to_json()
    stats.update({
        "provider": name,
        "model": getattr(provider, "model", None),
        "prompt": args.prompt,
        "image": image_note,
        "seed": args.seed,
        "grammar": grammar is not None,
    })
    if cache is not None:
        stats["cache"] = {"hits": cache.hits, "misses": cache.misses}
    if args.json:
        print_json({"trees": [t.to_dict() for t in result.accepted], "stats": stats})
    else:
        _print_table(result, stats, threshold)
    if len(result.accepted) < args.n:
        print(f"llmgpbt generate: accepted {len(result.accepted)} of {args.n} trees "
              f"({stats['answers']} answers spent of the budget)", file=sys.stderr)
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
