"""Export Gaitor's networks to ONNX: `python scripts/export_onnx.py [--out outputs/onnx]`.

Writes robot_encoder.onnx, terrain_encoder.onnx, decoder.onnx, performance_predictor.onnx,
planner.onnx (opset 17) and their manifest gaitor_onnx.json (inputs, outputs, normaliser,
latent layout) into ``--out``, each file atomically (docs/deployment.md). ``--check N`` then
compares them on onnxruntime with the numpy runtime on N inputs recorded in closed loop.
Needs the onnx extra: ``pip install -e ".[onnx]"``.
"""

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")  # one core, before numpy loads
os.environ.setdefault("OMP_NUM_THREADS", "1")

import argparse  # noqa: E402
import sys  # noqa: E402

from gaitor.checkpoint import load_checkpoint  # noqa: E402
from gaitor.onnx_export import export_onnx, read_models  # noqa: E402
from gaitor.policy import DEFAULT_WEIGHTS  # noqa: E402


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--checkpoint", default=str(DEFAULT_WEIGHTS),
                   help="Gaitor checkpoint (default: the shipped weights)")
    p.add_argument("--out", default="outputs/onnx", help="folder for the files")
    p.add_argument("--check", type=int, default=0, metavar="N",
                   help="compare onnxruntime with numpy on N recorded inputs (0: no check)")
    args = p.parse_args()
    if args.check < 0:
        p.error(f"--check takes a number of inputs >= 0, got {args.check}")
    try:
        bundle = load_checkpoint(args.checkpoint)
        paths = export_onnx(bundle, args.out)
    except (ImportError, FileNotFoundError, ValueError) as err:
        sys.exit(f"export_onnx: {err}")
    for name, path in paths.items():
        print(f"{name:22s} {path} ({path.stat().st_size / 1e6:.2f} MB)")
    if args.check:
        from gaitor.demo import DEMO_COMMAND, DEMO_SEED
        from gaitor.onnx_check import max_differences, record_inputs
        from gaitor.onnx_runtime import session

        sessions = {n: session(m) for n, m in read_models(args.out, bundle).items()}
        inputs = record_inputs(bundle, args.check, DEMO_SEED, DEMO_COMMAND)
        print(f"max |onnxruntime - numpy| on {args.check} recorded inputs:")
        for name, diff in max_differences(bundle, inputs, sessions).items():
            print(f"  {name:24s}{diff:10.2e}")


if __name__ == "__main__":
    main()
