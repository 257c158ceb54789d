"""The league: matches (`match`), single-process training (`train`), the self-play league
service on Ray (`service`, `workers`, `pool`, `curriculum`) and tournaments (`tournament`,
`ratings`, `report`); `cli` is the `league` command."""

from league.match import MatchConfig, MatchResult, play_match

__all__ = ["MatchConfig", "MatchResult", "play_match"]
