"""``rankorder export --target TARGET (NETWORK_FILE | RUN_DIR) --out DIR``.

Each target is a module of :mod:`rankorder.deploy` exposing
``export(network, out_dir, **options) -> Path`` (the manifest or summary it wrote).
"""

from __future__ import annotations

import hashlib
import importlib
from pathlib import Path

import typer

from rankorder.errors import RankorderError

TARGETS = {
    # target: module (each exposes export(network, out, source=path))
    "loihi2": "rankorder.deploy.loihi2",
    "nir": "rankorder.deploy.nir",
    "spinnaker": "rankorder.deploy.spinnaker",
}


def export(source: Path = typer.Argument(..., help="A network file or a run directory."),
           target: str = typer.Option(..., "--target", help="Deployment target."),
           out: Path = typer.Option(..., "--out", help="Output directory."),
           force: bool = typer.Option(False, "--force", help="Replace a non-empty --out whole."),
           nir_profile: str = typer.Option("default", "--nir-profile",
                                           help="--target nir: the graph for one consumer's importer "
                                                "(default, snntorch, spyx; docs/deploy.md).")):
    """Write deployment artifacts for a network (a trained one when given a run directory).

    The artifact is built in a hidden folder beside OUT and renamed onto it
    when complete, so OUT never mixes files of two exports.
    """
    from rankorder import runs

    if target not in TARGETS:
        raise RankorderError(f"--target must be one of {sorted(TARGETS) or 'none yet'}, got {target!r}")
    if nir_profile != "default" and target != "nir":
        raise RankorderError(f"--nir-profile is for --target nir, got --target {target!r}")
    if target == "nir":
        from rankorder.deploy.nir.profiles import check_profile

        check_profile(nir_profile)
    out = runs.claim(out)  # the lock is on OUT itself: an export into a sibling folder is not held up
    held = sorted(p.name for p in out.iterdir()) if out.is_dir() else []
    if held and not force:
        raise RankorderError(f"--out {str(out)!r} is not empty (it holds {', '.join(held[:3])}"
                             f"{', ...' if len(held) > 3 else ''}); --force replaces it whole")
    net = runs.network_from(source)
    module = importlib.import_module(TARGETS[target])
    with runs.staging(out, lock=out) as tmp:
        tmp = tmp.resolve()  # absolute: a writer may run a tool in another working directory
        options = {**target_options(target, net), **({"profile": nir_profile} if target == "nir" else {})}
        written = Path(module.export(net, tmp, source=source, **options))
    final = out / written.relative_to(tmp) if written.is_relative_to(tmp) else written
    typer.echo(f"wrote {final}")
    if target == "loihi2":  # to keep apart from the bundle: `rankorder check OUT --sha256 HEX` verifies against it
        typer.echo(f"{final.name} sha256 {hashlib.sha256(final.read_bytes()).hexdigest()}")


def target_options(target: str, net) -> dict:
    """What a target needs beyond the network, for a traversal network: a SpiNNaker bundle's example trials
    (the paper's objects), a Loihi 2 bundle's training phases."""
    if dict(net.metadata).get("builder") != "traversal_network":
        return {}
    if target == "spinnaker":
        return {"examples": spinnaker_examples(net)}
    if target == "loihi2":
        return {"training": loihi2_training(net)}
    return {}


def spinnaker_examples(net) -> tuple:
    """A traversal network's example trials for its SpiNNaker bundle: (stimulus, steps, labels) of the paper's
    objects, one noise-free and ``NOISY_TRIALS`` noisy traversals per class."""
    from rankorder.synthetic import example_traversals
    from rankorder.traversal import params_of, test_stimulus

    features, labels = example_traversals(params_of(net).n_classes)
    stim, steps = test_stimulus(net, features)
    return stim, steps, labels


def loihi2_training(net) -> list[dict]:
    """A traversal network's training phases for its Loihi 2 bundle: each class's teacher biases, in class order."""
    from rankorder.traversal import params_of, teacher_bias

    return [teacher_bias(net, c) for c in range(params_of(net).n_classes)]


def register(app: typer.Typer, experiment_app: typer.Typer) -> None:
    app.command("export")(export)
