#!/usr/bin/env python3
"""Writes the small ONNX policies of the test suite (tests/fixtures/policies/), with the `onnx`
package's helper API (no PyTorch needed):

    python -m pip install onnx && python scripts/policy_fixtures.py

Every model is one linear layer from the observation to 3 action values, with weights from a
formula the tests compute by hand (tests/it/policy_file.rs): for observation element i (row-
major over rows x features) and action a, w[i][a] = ((7 i + 3 a) mod 11 - 5) / 10, and the
bias of action a is a / 10.
  linear_rows.onnx      input (batch, 15, 7), a dynamic batch axis; Flatten then Gemm
  linear_flat_1.onnx    input (1, 105), a fixed batch of 1; Gemm
  linear_rows_10.onnx   input (batch, 10, 7): shaped for another scenario
  linear_rows_5a.onnx   input (batch, 15, 7), output (batch, 5): another action set
"""
import os

import onnx
from onnx import TensorProto, helper

OUT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "tests", "fixtures", "policies")


def weights(inputs, actions):
    w = [((7 * i + 3 * a) % 11 - 5) / 10 for i in range(inputs) for a in range(actions)]
    b = [a / 10 for a in range(actions)]
    return (helper.make_tensor("w", TensorProto.FLOAT, [inputs, actions], w),
            helper.make_tensor("b", TensorProto.FLOAT, [actions], b))


def linear(name, input_shape, rows, features, actions):
    inputs = rows * features
    w, b = weights(inputs, actions)
    nodes, gemm_input = [], "obs"
    if len(input_shape) == 3:
        nodes.append(helper.make_node("Flatten", ["obs"], ["flat"], axis=1))
        gemm_input = "flat"
    nodes.append(helper.make_node("Gemm", [gemm_input, "w", "b"], ["q"]))
    batch = input_shape[0]
    graph = helper.make_graph(
        nodes,
        name,
        [helper.make_tensor_value_info("obs", TensorProto.FLOAT, input_shape)],
        [helper.make_tensor_value_info("q", TensorProto.FLOAT, [batch, actions])],
        initializer=[w, b],
    )
    model = helper.make_model(graph, producer_name="cosim-fixtures",
                              opset_imports=[helper.make_opsetid("", 13)])
    model.ir_version = 8
    onnx.checker.check_model(model)
    onnx.save(model, os.path.join(OUT, name + ".onnx"))


os.makedirs(OUT, exist_ok=True)
linear("linear_rows", ["batch", 15, 7], 15, 7, 3)
linear("linear_flat_1", [1, 105], 15, 7, 3)
linear("linear_rows_10", ["batch", 10, 7], 10, 7, 3)
linear("linear_rows_5a", ["batch", 15, 7], 15, 7, 5)
print("wrote", sorted(os.listdir(OUT)))
