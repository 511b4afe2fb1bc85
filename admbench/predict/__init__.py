"""Prediction: from a checkpoint and stores to a complete prediction folder.

`model` loads a checkpoint's model and checks a store's input shapes against it; `stitch` predicts whole
sequences from windows; `router_weights` and `trajectory_plot` write what a prediction shows; `request`
names what a prediction is made from; `validation_record` is the run's record of what `best` was chosen on;
`folder` is the prediction folder (marker, completion record, hashes; what `eval` reads); `run` writes one
folder (`run_prediction`) and `seed_set` one per seed of a training seed set (`predict_seed_set`).

This file imports nothing: `admbench.predict.folder` sits in a lower layer than the rest of the package
(tests/test_layers.py), and importing it runs this file first.
"""
