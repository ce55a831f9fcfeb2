"""Open-loop evaluation on recorded RadarScenes-format data: the reachability ground truth
(:mod:`.reachability`, SPEC 11), the replay over sequences (:mod:`.replay`), its report
(:mod:`.replay_report`) and the simulated-against-recorded comparison (:mod:`.compare`).

Uses the algorithm (``saferad`` top level) and the format (:mod:`saferad.radarscenes`);
nothing of the algorithm imports it back.
"""
