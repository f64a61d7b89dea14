"""A Foxglove layout for a run's log, made with Foxglove's own layout model (foxglove-sdk's
`foxglove.layouts`): the arm in 3D (its URDF from /robot_description, posed by /tf), the joint
errors, the torques (commanded and delivered), the stability function and the network's messages.

    vdcsim layout --modules 3 -o docs/foxglove/vdcsim_3module.json
"""
from __future__ import annotations

import json

COLOURS = ("#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b", "#e377c2", "#7f7f7f", "#bcbd22",
           "#17becf")  # matplotlib's tab10, as vdcsim's figures use it


def layout(n: int) -> str:
    """The layout JSON for logs of n-module arms (the plots name each joint's field by index)."""
    import foxglove.layouts as fl

    def plot(title: str, y_label: str, series) -> fl.PlotPanel:
        return fl.PlotPanel(title=title, config=fl.PlotConfig(
            paths=[fl.PlotSeries(value=path, label=label, color=colour, line_style=style)
                   for path, label, colour, style in series],
            y_axis_label=y_label, show_legend=True, legend_display="top", x_axis_val="timestamp"))

    def joint(k: int) -> str:
        return COLOURS[k % len(COLOURS)]

    arm = fl.ThreeDeePanel(title="The arm: URDF from /robot_description, posed by /tf", config=fl.ThreeDeeConfig(
        follow_tf="world", fixed_frame="world",
        layers={"grid": fl.BaseRendererGridLayerSettings(instance_id="grid", layer_id="foxglove.Grid", size=2.0,
                                                          divisions=20, label="floor, 0.1 m"),
                "urdf": fl.BaseRendererUrdfLayerSettings(instance_id="urdf", layer_id="foxglove.Urdf",
                                                         label="vdcsim arm", source_type="topic",
                                                         topic="/robot_description", control_mode="transforms")},
        topics={"/robot": fl.BaseRendererSceneUpdateTopicSettings(visible=False)}))  # the same links as primitives
    errors = plot("Joint errors q_d − q (rad)", "rad",
                  [(f"/joints.error[{k}]", f"joint {k + 1}", joint(k), "solid") for k in range(n)])
    torques = plot("Joint torques: commanded τ (solid), delivered (dashed), τ* (dotted) (N m)", "N m",
                   [s for k in range(n) for s in ((f"/torques.tau[{k}]", f"τ{k + 1}", joint(k), "solid"),
                                                  (f"/torques.tau_applied[{k}]", f"τ{k + 1} delivered", joint(k),
                                                   "dashed"),
                                                  (f"/torques.tau_star[{k}]", f"τ*{k + 1}", joint(k), "dotted"))])
    stability = plot("Accompanying function ν (36)–(39) (J)", "J", [("/stability.nu", "ν", COLOURS[0], "solid")])
    network = fl.RawMessagesPanel(title="The period's messages: kind 0–3 = A–D, fate, send and arrival times (s)",
                                  config=fl.RawMessagesConfig(topic_path="/network"))
    column = fl.SplitContainer(direction="column", items=[fl.SplitItem(proportion=1, content=p)
                                                          for p in (errors, torques, stability)])
    right = fl.SplitContainer(direction="column", items=[fl.SplitItem(proportion=3, content=column),
                                                         fl.SplitItem(proportion=1, content=network)])
    content = fl.SplitContainer(direction="row", items=[fl.SplitItem(proportion=1, content=arm),
                                                        fl.SplitItem(proportion=1, content=right)])
    return json.dumps(json.loads(fl.Layout(content=content).to_json()), indent=2, ensure_ascii=False) + "\n"
