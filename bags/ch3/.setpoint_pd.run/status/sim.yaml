detail: 'done: 2400 steps in 6.59 s (364 steps/s)'
exit_code: 0
node: /sim
state: DONE
