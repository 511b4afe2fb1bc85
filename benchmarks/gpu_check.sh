#!/usr/bin/env bash
# One check of admbench on a CUDA machine (run from the repository root):
#   1. the `gpu` tests (training + validation + prediction on CUDA at fp32/bf16/fp16, mamba-ssm = pure PyTorch);
#   2. paper RLVIO and LVIO for fixed steps on a synthetic store at fp32 and bf16: samples/s, peak GPU memory,
#      mamba-ssm vs pure-PyTorch step time, projected hours for 50 epochs of KITTI 00-10 (23,201 frames);
#   3. paper RLVIO and LVIO inference at the stores' default sizes (LiDAR 64x1024, RGB 192x640, radar 100x64),
#      window and streaming frames/s at fp32 and bf16 with peak GPU memory, beside the paper's 60-70 FPS;
#   4. a 1-GPU torchrun run (NCCL) of the CLI with validation.
# Without CUDA it runs the same steps at toy size on the CPU (gpu tests skip, torchrun uses gloo), except step 3.
#   PYTHON=.venv/bin/python OUT=gpu_check_out STEPS=20 benchmarks/gpu_check.sh
set -euo pipefail
PY=${PYTHON:-python}
OUT=${OUT:-gpu_check_out}
STEPS=${STEPS:-20}
mkdir -p "$OUT"
if "$PY" -c 'import sys, torch; sys.exit(0 if torch.cuda.is_available() else 1)'; then
  DEVICE=cuda; SMALL=()
  nvidia-smi --query-gpu=name,memory.total,driver_version --format=csv || true
else
  DEVICE=cpu; SMALL=(--small); STEPS=${STEPS_CPU:-2}; export GPU_CHECK_WORKERS=${GPU_CHECK_WORKERS:-2}
  echo "no CUDA device: running the CPU-safe parts at toy size"
fi

echo "== 1. gpu tests"
"$PY" -m pytest -q -m gpu tests/train/test_gpu.py -p no:cacheprovider -rs

echo "== 2. throughput ($DEVICE)"
"$PY" benchmarks/gpu_check.py --out "$OUT" --steps "$STEPS" --device "$DEVICE" --workers "${GPU_CHECK_WORKERS:-4}" "${SMALL[@]}"

echo "== 3. inference at the paper's input size ($DEVICE)"
if [ "$DEVICE" = cuda ]; then
  "$PY" benchmarks/bench_model.py --resolution paper --device cuda --json "$OUT/inference_paper.json" \
    | tee "$OUT/inference_paper.txt"
  echo "paper: 60-70 FPS on an RTX 3050 Ti; here, frames/s:" \
    "$(grep -E '^  (RLVIO|LVIO) ' "$OUT/inference_paper.txt" | awk '{printf "%s %s window %s streaming %s; ", $1, $2, $3, $4}')"
else
  echo "skipped: seconds per frame on a CPU (benchmarks/bench_model.py --resolution paper measures it, ~2 min)"
fi

echo "== 4. torchrun, 1 process"
TORCHRUN=("$PY" -m torch.distributed.run)
rm -rf "$OUT/torchrun"
"${TORCHRUN[@]}" --standalone --nproc_per_node 1 -m admbench.cli.main train tiny --store "$OUT/synthetic.zarr" \
  --out "$OUT/torchrun" --epochs 1 --device "$DEVICE" --quiet --set model.sensors=RLVIO --set train.window=4 \
  --val-sequences b 2>&1 | tee "$OUT/torchrun.log"
want=$([ "$DEVICE" = cuda ] && echo nccl || echo gloo)
grep -q "process group $want" "$OUT/torchrun.log" || { echo "torchrun did not use $want"; exit 1; }
echo "torchrun ($want) ok: $(tail -1 "$OUT/torchrun/metrics.jsonl" | cut -c1-200)"
