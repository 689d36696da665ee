#!/bin/bash
cd /work/runs/speed3
run() { /usr/bin/time -v ./pm2d-$1 run $2.toml --threads 2 --quiet --out $2-$1 > $2-$1.log 2> $2-$1.err; }
run new urm-s3
run base urm-s3
run new l3-sb-s1
