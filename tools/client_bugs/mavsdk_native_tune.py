"""Reproduction (no vehicle, no mavquad): the native `mavsdk` 4.1.0 package's Tune plugin
cannot convert any TuneDescription to its C struct -- int() of the song_elements list:
    python repro_native_tune.py
    -> TypeError: int() argument must be ... not 'list'   (mavsdk/plugins/tune/tune.py:117)
"""
from mavsdk.plugins.tune import SongElement, TuneDescription
TuneDescription([SongElement.DURATION_4, SongElement.NOTE_C], 200).to_c_struct()
print("converted")
