"""Ball-in-a-cup: a 3-joint arm swings a ball on a string into the cup it holds (MuJoCo)."""
