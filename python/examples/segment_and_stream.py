"""Recognise a demonstration offline and online from Python.

    python examples/segment_and_stream.py [DEMO.csv | BAG] [--model MODEL.json]

Without a file it simulates a stamping demonstration of an unseen teacher; without a model
it uses the built-in default model (trained once, about a minute, then cached).
"""

import argparse
import tempfile
from pathlib import Path

import skillseg


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("demo", nargs="?", help="CSV v1 file or rosbag2 bag")
    parser.add_argument("--model", help="model file (default: the built-in default model)")
    args = parser.parse_args()

    model = skillseg.Model.load(args.model) if args.model else skillseg.Model.default()
    if args.demo:
        demo = skillseg.read(args.demo)
    else:
        directory = Path(tempfile.mkdtemp())
        skillseg.simulate(directory, users=4, kinds=["stamping"], families=["bench"])
        demo = skillseg.read(directory / "user4-stamping.csv")
    print(demo)

    # Offline: the whole recording at once (the GIL is released meanwhile).
    program = model.recognize(demo)
    print(program.to_dataframe()[["label", "start", "end", "peak_force", "novelty"]])

    # Online: as a robot driver would, one sample per control cycle.
    recognizer = model.online()
    online = []
    for sample in demo.samples():
        for event in recognizer.push(*sample):
            if isinstance(event, skillseg.Event.Finalized):
                for segment in event.segments:
                    print(f"  final at {sample[0]:7.2f} s: {segment}")
                online.extend(event.segments)
    for event in recognizer.finish():
        if isinstance(event, skillseg.Event.Finalized):
            online.extend(event.segments)
    print("online equals offline:", online == program.segments)

    if demo.labels is not None:
        truth = demo.to_dataframe()["label"]
        print("ground truth:", [label for i, label in enumerate(truth) if i == 0 or truth[i - 1] != label])
    print("recognised:  ", program.sequence)


if __name__ == "__main__":
    main()
