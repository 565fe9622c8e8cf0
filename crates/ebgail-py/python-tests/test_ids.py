"""Ids that share a name with one of Gymnasium's classic-control tasks (which take discrete
actions and pay other rewards) say, where the ids are listed, that they are other tasks."""

from pathlib import Path

import gymnasium as gym

import ebgail_rs

DOCS = Path(__file__).resolve().parents[3] / "docs" / "python.md"


def classic_control_names() -> set[str]:
    return {
        spec.name
        for spec in gym.registry.values()
        if spec.namespace is None
        and str(spec.entry_point).startswith("gymnasium.envs.classic_control")
    }


def test_ids_named_like_gymnasiums_classic_tasks_say_they_are_the_papers():
    shared = [gid for gid in ebgail_rs.ids() if gym.spec(gid).name in classic_control_names()]
    assert shared == [
        "ebgail_rs/CartPole-v1",
        "ebgail_rs/MountainCar-v1",
        "ebgail_rs/Acrobot-v1",
    ]
    docs = DOCS.read_text(encoding="utf-8")
    note = docs[docs.index("**Not Gymnasium's tasks of the same name.**") :]
    for gid in shared:
        assert f"``{gid}``" in ebgail_rs.__doc__, gid
        assert f"`{gid}`" in note[:1500], gid
    assert "continuous-action" in ebgail_rs.__doc__ and "continuous-action" in note[:1500]
