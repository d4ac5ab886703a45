"""peic's Python side: ``peic.launch`` starts and tears down the processes of a run over LCM."""
