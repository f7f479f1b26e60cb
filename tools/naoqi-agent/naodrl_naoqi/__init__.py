"""naodrl's NAOqi agent: the robot side of the naodrl link on a real NAO (V5/V6, NAOqi 2.8).

`python -m naodrl_naoqi.agent` talks to NAOqi through libqi-python (`qi`) and to the link
through eclipse-zenoh; `python -m naodrl_naoqi.standin` is a NAOqi stand-in for tests (same
libqi, the plant's physics through NaoPlant.fmu in fmpy). See the README's "On a real NAO".
"""
