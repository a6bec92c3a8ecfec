# perception/
